# nrlab_add_library(NAME DIR [PUBLIC_LIBS ...] [PRIVATE_LIBS ...])
# One library per top-level folder; sources are every .cpp below DIR (globbed with
# CONFIGURE_DEPENDS so new files need no CMake edit).
function(nrlab_add_library name dir)
  cmake_parse_arguments(ARG "" "" "PUBLIC_LIBS;PRIVATE_LIBS" ${ARGN})
  file(GLOB_RECURSE sources CONFIGURE_DEPENDS ${dir}/*.cpp)
  add_library(${name} STATIC ${sources})
  target_include_directories(${name} PUBLIC ${CMAKE_SOURCE_DIR})
  target_link_libraries(${name} PUBLIC ${ARG_PUBLIC_LIBS} nrlab_options PRIVATE nrlab_warnings ${ARG_PRIVATE_LIBS})
endfunction()
