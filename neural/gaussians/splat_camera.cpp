// SplatCamera: the rasterizer's pinhole camera (camera_from_world in OpenCV axes) from a
// dataset frame's OpenGL world_from_camera.
#include <cmath>

#include "core/base/check.h"
#include "core/base/format.h"
#include "core/camera/camera.h"
#include "neural/gaussians/rasterize.h"

namespace nrlab::neural {

SplatCamera SplatCamera::from_frame(const datasets::DatasetFrame& frame) {
  // GL -> CV flips the camera's y and z axes; the inverse of world_from_cv_camera is
  // camera_from_world (Transform keeps an inverse computed in double precision).
  const Transform camera_from_world = world_from_cv_camera(frame.world_from_camera).inverse();
  const Matrix4& m = camera_from_world.matrix();
  SplatCamera camera;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) camera.rotation[3 * r + c] = m.m[r][c];
    camera.translation[r] = m.m[r][3];
  }
  const datasets::Intrinsics& k = frame.intrinsics;
  camera.fx = k.fx;
  camera.fy = k.fy;
  camera.cx = k.cx;
  camera.cy = k.cy;
  camera.width = k.width;
  camera.height = k.height;
  return camera;
}

std::array<double, 3> SplatCamera::position() const {
  // The centre c solves R c + t = 0. R may carry a uniform scale (the dataset formats accept
  // rigid-plus-scale poses), so solve with the inverse (Cramer's rule) rather than R^T.
  const auto& r = rotation;
  const double c00 = r[4] * r[8] - r[5] * r[7], c01 = r[5] * r[6] - r[3] * r[8],
               c02 = r[3] * r[7] - r[4] * r[6];
  const double det = r[0] * c00 + r[1] * c01 + r[2] * c02;
  NR_CHECK_MSG(std::isfinite(det) && det != 0, "SplatCamera: singular rotation ({})", to_string());
  // inverse(R) = adjugate(R) / det; adjugate(R)[i][j] is the cofactor of R[j][i].
  const double inv[9] = {c00 / det,
                         (r[2] * r[7] - r[1] * r[8]) / det,
                         (r[1] * r[5] - r[2] * r[4]) / det,
                         c01 / det,
                         (r[0] * r[8] - r[2] * r[6]) / det,
                         (r[2] * r[3] - r[0] * r[5]) / det,
                         c02 / det,
                         (r[1] * r[6] - r[0] * r[7]) / det,
                         (r[0] * r[4] - r[1] * r[3]) / det};
  std::array<double, 3> c{};
  for (int i = 0; i < 3; ++i)
    c[i] = -(inv[3 * i] * translation[0] + inv[3 * i + 1] * translation[1] +
             inv[3 * i + 2] * translation[2]);
  return c;
}

std::string SplatCamera::to_string() const {
  const auto& r = rotation;
  return format(
      "SplatCamera({}x{}, fx {}, fy {}, cx {}, cy {}, camera_from_world R [[{}, {}, {}], [{}, {}, "
      "{}], [{}, {}, {}]] t [{}, {}, {}])",
      width, height, fx, fy, cx, cy, r[0], r[1], r[2], r[3], r[4], r[5], r[6], r[7], r[8],
      translation[0], translation[1], translation[2]);
}

}  // namespace nrlab::neural
