# Use ccache when it is installed: rebuilds after a branch switch take seconds, not minutes.
find_program(NRLAB_CCACHE ccache)
if(NRLAB_CCACHE AND NOT CMAKE_CXX_COMPILER_LAUNCHER)
  set(CMAKE_CXX_COMPILER_LAUNCHER ${NRLAB_CCACHE})
  message(STATUS "nrlab: using ccache (${NRLAB_CCACHE})")
endif()
