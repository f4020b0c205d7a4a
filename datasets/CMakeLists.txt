# nrlab_datasets: multi-view datasets rendered from scenes, camera paths, dataset formats
# (Blender/instant-ngp transforms.json, COLMAP models). Never includes LibTorch.
nrlab_add_library(nrlab_datasets ${CMAKE_CURRENT_SOURCE_DIR} PUBLIC_LIBS nrlab_core Eigen3::Eigen
                  PRIVATE_LIBS ${OpenCV_LIBS})
target_include_directories(nrlab_datasets PRIVATE ${OpenCV_INCLUDE_DIRS})
