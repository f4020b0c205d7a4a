# nrlab_datasets: multi-view datasets rendered from scenes, camera paths, dataset formats
# (Blender/instant-ngp transforms.json, COLMAP models). Never includes LibTorch.
nrlab_add_library(nrlab_datasets ${CMAKE_CURRENT_SOURCE_DIR} PUBLIC_LIBS nrlab_core Eigen3::Eigen
                  PRIVATE_LIBS ${OpenCV_LIBS})
target_include_directories(nrlab_datasets PRIVATE ${OpenCV_INCLUDE_DIRS})
# Eigen's dynamic-size matrix products (Eigen::umeyama) trip GCC 12's -Wmaybe-uninitialized and
# -Warray-bounds inside its own AVX-512 intrinsics headers (false positives in Eigen's gemm
# packing and unaligned loads of 3-vectors).
set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/colmap/pose_alignment.cpp
                            PROPERTIES COMPILE_OPTIONS "-Wno-maybe-uninitialized;-Wno-array-bounds")
