# Every tests/**/test_*.cpp is one GoogleTest executable. Its ctest label comes from a line
#   // nrlab-test-labels: unit statistical
# near the top of the file (default: unit). Labels: unit, statistical, integration, slow;
# the README's test command runs everything except `slow`.
include(GoogleTest)

file(GLOB_RECURSE NRLAB_TEST_HARNESS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/testing/*.cpp)
list(REMOVE_ITEM NRLAB_TEST_HARNESS ${CMAKE_CURRENT_SOURCE_DIR}/testing/main.cpp)
add_library(nrlab_testing STATIC ${NRLAB_TEST_HARNESS})
target_include_directories(nrlab_testing PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(nrlab_testing PUBLIC nrlab_core GTest::gtest GTest::gmock PRIVATE nrlab_warnings)
target_compile_definitions(nrlab_testing PUBLIC
  NRLAB_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
  NRLAB_BINARY_DIR="${CMAKE_BINARY_DIR}")

# One main() per library level (tests/testing/main.cpp): it calls the register function of the
# libraries the tests of that folder link, then runs GoogleTest.
set(NRLAB_TEST_LEVELS
  "core|nrlab_core|core/register.h|nrlab::register_core"
  "datasets|nrlab_datasets|datasets/register.h|nrlab::datasets::register_datasets"
  "classical|nrlab_classical|classical/register.h|nrlab::classical::register_classical"
  "neural|nrlab_neural|neural/register.h|nrlab::neural::register_neural"
  "scripts|nrlab_cli|scripts/cli/register_all.h|nrlab::register_all")
foreach(level IN LISTS NRLAB_TEST_LEVELS)
  string(REPLACE "|" ";" parts "${level}")
  list(GET parts 0 name)
  list(GET parts 1 lib)
  list(GET parts 2 header)
  list(GET parts 3 fn)
  add_library(nrlab_test_main_${name} STATIC ${CMAKE_CURRENT_SOURCE_DIR}/testing/main.cpp)
  target_link_libraries(nrlab_test_main_${name} PUBLIC ${lib} GTest::gtest PRIVATE nrlab_warnings)
  target_include_directories(nrlab_test_main_${name} PRIVATE ${CMAKE_SOURCE_DIR})
  target_compile_definitions(nrlab_test_main_${name} PRIVATE
    "NRLAB_TEST_REGISTER_HEADER=\"${header}\"" NRLAB_TEST_REGISTER=${fn})
endforeach()

file(GLOB_RECURSE NRLAB_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
# These compare BSDF values computed here (frames and BxDFs inline) with bsdf.cpp's and the
# vector lanes', to the bit or within 1e-6: compiled like bsdf.cpp and the path tracer, without
# FMA contraction (see core/CMakeLists.txt).
set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/core/bsdf/test_bsdf_ahead.cpp
                            ${CMAKE_CURRENT_SOURCE_DIR}/core/bsdf/test_bsdf_wrapper.cpp PROPERTIES
  COMPILE_OPTIONS -ffp-contract=off)
foreach(src IN LISTS NRLAB_TEST_SOURCES)
  file(RELATIVE_PATH rel ${CMAKE_CURRENT_SOURCE_DIR} ${src})
  get_filename_component(rel_dir ${rel} DIRECTORY)
  get_filename_component(stem ${rel} NAME_WE)
  # tests/core/base/test_config.cpp -> core_base_test_config
  string(REPLACE "/" "_" prefix "${rel_dir}")
  set(target "${prefix}_${stem}")
  if(prefix STREQUAL "")
    set(target "${stem}")
  endif()
  # Which library the test needs follows from its folder (neural tests link LibTorch).
  string(REGEX MATCH "^[a-z]+" top "${rel_dir}")
  set(libs nrlab_testing nrlab_test_main_${top})
  file(STRINGS ${src} label_line REGEX "^// nrlab-test-labels:" LIMIT_COUNT 1)
  set(labels unit)
  if(label_line)
    string(REGEX REPLACE "^// nrlab-test-labels:[ ]*" "" labels "${label_line}")
    string(REPLACE " " ";" labels "${labels}")
  endif()
  add_executable(${target} ${src})
  set_target_properties(${target} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
  target_link_libraries(${target} PRIVATE ${libs} nrlab_warnings)
  if(top STREQUAL "neural")
    # LibTorch's headers cost ~20 s per translation unit: reuse the library's precompiled one.
    # The header was compiled with the library's -fPIC; GCC rejects it under -fPIE.
    target_precompile_headers(${target} REUSE_FROM nrlab_neural)
    target_compile_options(${target} PRIVATE -fPIC)
  endif()
  gtest_discover_tests(${target}
    DISCOVERY_MODE PRE_TEST
    WORKING_DIRECTORY ${CMAKE_BINARY_DIR}
    PROPERTIES LABELS "${labels}")
endforeach()

# The fused MLP's AVX2 and SSE forms and its float32 emulation of bf16 products: the library is
# built for this machine's CPU (-march=native), so they would never run in a test. Each test
# executable compiles neural/network/fused_mlp_kernels.cpp again for one ISA (a later -march
# replaces -march=native whole) and checks it against tests/neural/isa/isa_fused_mlp.cpp's
# float64 reference; on a CPU without AVX2 the x86-64-v3 one skips.
if(CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64" AND CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  foreach(isa "x86-64-v3|avx2" "x86-64|sse")
    string(REPLACE "|" ";" parts "${isa}")
    list(GET parts 0 march)
    list(GET parts 1 simd)
    set(kernels ${CMAKE_CURRENT_BINARY_DIR}/isa_fused_mlp_kernels_${simd}.cpp)
    file(CONFIGURE OUTPUT ${kernels} CONTENT "#include \"neural/network/fused_mlp_kernels.cpp\"\n")
    set_source_files_properties(${kernels} PROPERTIES COMPILE_OPTIONS "-march=${march};-ffp-contract=fast")
    set(target neural_isa_fused_mlp_${simd})
    add_executable(${target} ${CMAKE_CURRENT_SOURCE_DIR}/neural/isa/isa_fused_mlp.cpp ${kernels})
    set_target_properties(${target} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
    target_include_directories(${target} PRIVATE ${CMAKE_SOURCE_DIR})
    target_compile_definitions(${target} PRIVATE NRLAB_EXPECTED_SIMD="${simd}")
    target_link_libraries(${target} PRIVATE nrlab_core GTest::gtest_main nrlab_warnings)
    gtest_discover_tests(${target} TEST_PREFIX "${simd}."
      DISCOVERY_MODE PRE_TEST
      WORKING_DIRECTORY ${CMAKE_BINARY_DIR}
      PROPERTIES LABELS unit)
  endforeach()
endif()

# The report's figure script checks itself: every figure kind, error bands, log axes, the Pareto
# front against hand-computed fronts, and bad specs (exit code 2, nothing written). Debian's
# interpreter has python3-matplotlib; another python3 earlier on PATH may not.
add_test(NAME ReportFigures.SelfTest
         COMMAND /usr/bin/python3 ${CMAKE_SOURCE_DIR}/scripts/report/figures.py --self-test)
set_tests_properties(ReportFigures.SelfTest PROPERTIES LABELS unit)
