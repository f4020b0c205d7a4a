// The camera and options of the Gaussian-splatting rasterizer (rasterize.h), apart from
// LibTorch so that the fused kernels (rasterize_kernels.cpp) compile without it.
#pragma once

#include <array>
#include <string>

#include "datasets/formats/blender_dataset.h"

namespace nrlab::neural {

/// The tile size in pixels (both axes).
inline constexpr int kSplatTile = 16;

/// A pinhole camera as the rasterizer sees it, in OpenCV axes (x right, y down, z forward).
struct SplatCamera {
  std::array<double, 9> rotation{1, 0, 0, 0, 1, 0, 0, 0, 1};  ///< camera_from_world, row-major
  std::array<double, 3> translation{0, 0, 0};                  ///< camera_from_world
  double fx = 1, fy = 1, cx = 0, cy = 0;  ///< pixels; pixel (i, j)'s centre is (i + 0.5, j + 0.5)
  int width = 0, height = 0;

  /// The camera of a dataset frame (its GL world_from_camera turned into CV camera_from_world).
  static SplatCamera from_frame(const datasets::DatasetFrame& frame);
  /// The camera centre in world space.
  std::array<double, 3> position() const;
  std::string to_string() const;
};

struct RasterOptions {
  double near = 0.01;              ///< Gaussians with camera-space z below this are culled
  double low_pass = 0.3;           ///< added to the 2D covariance's diagonal (pixels^2)
  double alpha_max = 0.99;         ///< a Gaussian covers at most this fraction of a pixel (< 1)
  double alpha_min = 1.0 / 255.0;  ///< contributions below this are skipped
  double min_transmittance = 1e-4; ///< a pixel stops before its transmittance falls below this
};

}  // namespace nrlab::neural
