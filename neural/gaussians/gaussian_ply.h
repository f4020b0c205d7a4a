// 3D Gaussian splatting models in the .ply layout of the original implementation
// (graphdeco-inria/gaussian-splatting, scene/gaussian_model.py: save_ply, load_ply) that viewers
// and other trainers read. One `vertex` per Gaussian, float32 properties in this order:
//   x y z            position, world space
//   nx ny nz         unused (the original writes zeros; read and ignored here)
//   f_dc_0..2        SH coefficient 0 (DC) of R, G, B
//   f_rest_0..       SH coefficients 1..K-1 of each channel, channel-major:
//                    f_rest_{c (K-1) + (k-1)} is coefficient k of channel c (0 R, 1 G, 2 B),
//                    K = (degree + 1)^2: 0, 9, 24 or 45 of them for degrees 0..3
//   opacity          before the sigmoid (a logit)
//   scale_0..2       before exp (log scales)
//   rot_0..3         quaternion w, x, y, z, not normalized
// (62 floats at degree 3.) Values are stored before activation, as the trainer optimizes them.
//
// Colour convention (the original's RGB2SH / SH2RGB, utils/sh_utils.py): a Gaussian's colour
// seen from direction d is max(SH(d) + 0.5, 0) per channel, SH(d) = sum_k c_k Y_k(d) with the
// real SH basis (Y_0 = kShY00 = 0.28209479177387814 = 1 / (2 sqrt(pi))). A constant colour
// rgb is thus f_dc = (rgb - 0.5) / 0.28209479177387814 with all higher coefficients 0.
//
// Plain C++ (no LibTorch), so that converting files costs no tensor code.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "core/math/spherical_harmonics.h"

namespace nrlab::neural {

/// SH coefficients per colour channel stored in a GaussianCloud (degree 3).
constexpr int kGaussianShCoefficients = 16;

/// The DC coefficient that shows colour `rgb` (one channel, 0..1) from every direction.
inline float rgb_to_sh_dc(float rgb) {
  return static_cast<float>((rgb - 0.5) / kShY00);
}
/// The colour a DC coefficient shows (before the clamp at 0).
inline float sh_dc_to_rgb(float dc) {
  return static_cast<float>(dc * kShY00 + 0.5);
}

/// A set of 3D Gaussians, values before activation, as the .ply file stores them.
struct GaussianCloud {
  int64_t count = 0;             ///< number of Gaussians N
  int sh_degree = 0;             ///< SH degree in use, 0..3; coefficients above it are 0
  std::vector<float> positions;  ///< [N,3] x y z, world space
  std::vector<float> sh;         ///< [N,16,3] coefficient k (0 = DC) of channel c at (n*16+k)*3+c
  std::vector<float> opacity_logits;  ///< [N] opacity before the sigmoid
  std::vector<float> log_scales;      ///< [N,3] per-axis scale before exp
  std::vector<float> rotations;       ///< [N,4] quaternion w x y z, not normalized

  /// Sets the count and sizes every array for `n` Gaussians (new values 0).
  void resize(int64_t n);
  /// "N Gaussians, SH degree D".
  std::string to_string() const;
};

/// Reads a 3D Gaussian splatting .ply (any PLY format, any property order; nx ny nz and other
/// extra properties ignored). The SH degree follows from the number of f_rest_i properties
/// (0, 9, 24, 45: degree 0..3), or from a `comment nrlab sh_degree D` line write_gaussian_ply
/// adds when it pads a lower degree. InputError naming the file for: a missing required
/// property (all of them listed), an f_rest count that is no degree's or f_rest indices that
/// are not 0..n-1 (what was found listed), NaN or Inf in a value used (the vertex and the
/// property named), a `nrlab sh_degree` comment that is not a degree up to the file's or with
/// nonzero coefficients above it, and every error of datasets::read_ply.
GaussianCloud read_gaussian_ply(const std::filesystem::path& path);

/// Writes `cloud` in the full degree-3 layout above (62 float32 properties, 45 f_rest with
/// zeros beyond the cloud's degree, nx ny nz = 0), binary little endian, through a temporary
/// name renamed over `path`. Comment lines name nrlab and the cloud's SH degree. Array sizes
/// must fit the count (InternalError); values are written as they are, NaN included.
void write_gaussian_ply(const std::filesystem::path& path, const GaussianCloud& cloud);

/// The 62 property names of the layout, in file order.
std::vector<std::string> gaussian_ply_property_names();

}  // namespace nrlab::neural
