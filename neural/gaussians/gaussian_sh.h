// View-dependent colour of Gaussians from real spherical harmonics, with the basis, sign
// convention and constants of 3D Gaussian splatting (graphdeco-inria utils/sh_utils.py
// eval_sh, which gsplat follows): colour = max(sum_k Y_k(dir) sh_k + 0.5, 0), dir the unit
// vector from the camera centre to the Gaussian. Plain LibTorch ops: autograd is the backward,
// through dir to the means included.
#pragma once

#include <array>

#include <torch/torch.h>

namespace nrlab::neural {

/// The highest SH degree (band) sh_to_color evaluates.
inline constexpr int kMaxGaussianShDegree = 3;

/// The number of SH coefficients of bands 0..degree: (degree + 1)^2 (degree >= 0).
int sh_coefficients(int degree);

/// Colours [N, 3] (the dtype of `sh`) of N Gaussians seen from `camera_position` (world
/// space), evaluating bands 0..`degree` (0..kMaxGaussianShDegree) of their SH coefficients.
/// sh [N, K, 3] float32 or float64, coefficient-major with the channel last, k = 0 the DC term,
/// K >= sh_coefficients(degree) (16 when stored for degree 3; the extra ones are ignored);
/// means [N, 3] world space, same dtype. A Gaussian at the camera centre has no direction:
/// it gets its DC colour (dir = 0), with finite gradients. Differentiable in sh and means.
torch::Tensor sh_to_color(const torch::Tensor& sh, const torch::Tensor& means,
                          const std::array<double, 3>& camera_position, int degree);

}  // namespace nrlab::neural
