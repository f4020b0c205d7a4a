cmake_minimum_required(VERSION 3.25)
project(nrlab VERSION 0.1.0 LANGUAGES CXX)

# Release unless told otherwise: every number nrlab prints is a measurement, and a Debug build
# would make them meaningless.
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)

option(NRLAB_BUILD_TESTS "Build the GoogleTest suite" ON)
option(NRLAB_NATIVE "Compile for the build machine's CPU (-march=native)" ON)

list(APPEND CMAKE_MODULE_PATH ${CMAKE_SOURCE_DIR}/cmake)
include(Ccache)
include(Warnings)
include(Dependencies)
include(NrlabTargets)

add_subdirectory(core)
add_subdirectory(datasets)
add_subdirectory(classical)
add_subdirectory(neural)
add_subdirectory(scripts)

if(NRLAB_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
