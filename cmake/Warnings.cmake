# One INTERFACE target carries the warning flags; every nrlab target links it.
add_library(nrlab_warnings INTERFACE)
target_compile_options(nrlab_warnings INTERFACE
  -Wall -Wextra -Wpedantic -Wshadow=local -Wnon-virtual-dtor -Woverloaded-virtual
  -Wno-missing-field-initializers
  # GCC 12 reports false -Wrestrict positives inside libstdc++'s std::string at -O2/-O3
  # (GCC bugs 105329 and 105651); they are not in nrlab's code.
  $<$<AND:$<CXX_COMPILER_ID:GNU>,$<VERSION_LESS:$<CXX_COMPILER_VERSION>,13>>:-Wno-restrict>)

# Code generation flags shared by every target.
add_library(nrlab_options INTERFACE)
if(NRLAB_NATIVE)
  target_compile_options(nrlab_options INTERFACE -march=native)
endif()
# No errno from math functions (nrlab never reads it after one): sqrt is then one instruction
# instead of a compare, a branch and a libm call for negative inputs, and FP code schedules
# and vectorizes freely. No trapping FP either (nothing reads FP exception flags), so
# branches over FP arithmetic may become selects. Neither changes any computed value.
target_compile_options(nrlab_options INTERFACE -fno-math-errno -fno-trapping-math)
