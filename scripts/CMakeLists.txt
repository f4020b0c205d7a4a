# The `nrlab` command: scripts/main.cpp plus the nrlab_cli library (subcommands in scripts/cli/,
# benchmarks in scripts/bench/), so tests can call subcommands in-process.
if(NOT EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/main.cpp)
  return()
endif()
file(GLOB_RECURSE NRLAB_CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cli/*.cpp
     ${CMAKE_CURRENT_SOURCE_DIR}/bench/*.cpp)
add_library(nrlab_cli STATIC ${NRLAB_CLI_SOURCES})
target_include_directories(nrlab_cli PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(nrlab_cli PUBLIC nrlab_core nrlab_datasets nrlab_classical nrlab_neural
                      PRIVATE nrlab_warnings)
# `nrlab report` finds scripts/report/figures.py in the source tree it was built from.
set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/cli/report_tools.cpp PROPERTIES
  COMPILE_DEFINITIONS "NRLAB_SOURCE_DIR=\"${CMAKE_SOURCE_DIR}\"")

add_executable(nrlab ${CMAKE_CURRENT_SOURCE_DIR}/main.cpp)
target_link_libraries(nrlab PRIVATE nrlab_cli nrlab_warnings)
