# One INTERFACE target carries the warning flags; every nrlab target links it.
add_library(nrlab_warnings INTERFACE)
target_compile_options(nrlab_warnings INTERFACE
  -Wall -Wextra -Wpedantic -Wshadow=local -Wnon-virtual-dtor -Woverloaded-virtual
  -Wno-missing-field-initializers)

# Code generation flags shared by every target.
add_library(nrlab_options INTERFACE)
if(NRLAB_NATIVE)
  target_compile_options(nrlab_options INTERFACE -march=native)
endif()
