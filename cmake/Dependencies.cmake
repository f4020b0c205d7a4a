# Every third-party package comes from Debian 12 (scripts/install-deps.sh installs them).
set(NRLAB_MISSING_HINT "run scripts/install-deps.sh to install nrlab's Debian packages")

find_package(Threads REQUIRED)
find_package(embree 3 REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(TinyGLTF REQUIRED)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
# OpenCV's camera models (undistortion of COLMAP cameras' points) in nrlab_datasets.
find_package(OpenCV 4 REQUIRED COMPONENTS core calib3d)
# OpenImageIO's CMake package needs openimageio-tools (it references /usr/bin/iconvert).
find_package(OpenImageIO REQUIRED)
find_package(Torch REQUIRED)
if(NRLAB_BUILD_TESTS)
  find_package(GTest REQUIRED)
endif()
find_package(benchmark QUIET)
