# nrlab_core: base utilities, config, math, sampling, images, scenes, cameras, Embree, rendering.
# Never includes LibTorch, so it builds fast and most tests need only it.
set(NRLAB_GENERATED_DIR ${CMAKE_BINARY_DIR}/generated)
add_custom_target(nrlab_git_revision
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${CMAKE_SOURCE_DIR}
          -DOUTPUT=${NRLAB_GENERATED_DIR}/git_revision.cpp -P ${CMAKE_SOURCE_DIR}/cmake/GitRevision.cmake
  BYPRODUCTS ${NRLAB_GENERATED_DIR}/git_revision.cpp
  COMMENT "Recording the git revision"
  VERBATIM)

# Built-in scenes are YAML files under configs/scenes/builtin/, embedded into the library so that
# `scene: builtin:NAME` works from any folder.
file(GLOB NRLAB_BUILTIN_SCENES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/configs/scenes/builtin/*.yaml)
add_custom_command(
  OUTPUT ${NRLAB_GENERATED_DIR}/builtin_scenes.cpp
  COMMAND ${CMAKE_COMMAND} -DOUTPUT=${NRLAB_GENERATED_DIR}/builtin_scenes.cpp
          "-DINPUTS=${NRLAB_BUILTIN_SCENES}" -P ${CMAKE_SOURCE_DIR}/cmake/EmbedFiles.cmake
  DEPENDS ${NRLAB_BUILTIN_SCENES} ${CMAKE_SOURCE_DIR}/cmake/EmbedFiles.cmake
  COMMENT "Embedding built-in scenes"
  VERBATIM)

nrlab_add_library(nrlab_core ${CMAKE_CURRENT_SOURCE_DIR}
  PUBLIC_LIBS Threads::Threads
  PRIVATE_LIBS yaml-cpp embree OpenImageIO::OpenImageIO TinyGLTF::TinyGLTF)
target_sources(nrlab_core PRIVATE ${NRLAB_GENERATED_DIR}/git_revision.cpp
                                  ${NRLAB_GENERATED_DIR}/builtin_scenes.cpp)
add_dependencies(nrlab_core nrlab_git_revision)
set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/base/version.cpp PROPERTIES
  COMPILE_DEFINITIONS "NRLAB_VERSION=\"${PROJECT_VERSION}\";NRLAB_BUILD_TYPE=\"${CMAKE_BUILD_TYPE}\"")
# LightSet::choose_and_sample() and MaterialBxdfs::diffuse_ahead() repeat the scalar light
# sampling and Lambertian BSDF in vector lanes, bit for bit: neither side may fuse a multiply
# and an add that the other does not (the path tracer builds its BSDFs inline).
set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/lights/area_light.cpp
                            ${CMAKE_CURRENT_SOURCE_DIR}/lights/light_set.cpp
                            ${CMAKE_CURRENT_SOURCE_DIR}/bsdf/bsdf.cpp
                            ${CMAKE_CURRENT_SOURCE_DIR}/bsdf/material_bxdfs.cpp
                            ${CMAKE_CURRENT_SOURCE_DIR}/render/integrators/path.cpp PROPERTIES
  COMPILE_OPTIONS -ffp-contract=off)
