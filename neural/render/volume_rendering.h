// Volume-rendering compositing of packed ray samples (NeRF's quadrature, as instant-ngp and
// nerfacc do it): per ray, alpha_i = 1 - exp(-sigma_i dt_i), T_i = prod_{j<i} (1 - alpha_j),
// w_i = T_i alpha_i,
//   color   = sum_i w_i c_i + T_end background
//   opacity = sum_i w_i = 1 - T_end
//   depth   = sum_i w_i t_i
// with early termination once the transmittance falls below a threshold (later samples do
// not contribute and get zero gradients). `composite` is a fused C++ loop per ray with its own
// backward pass; `composite_reference` computes the same from plain LibTorch ops (autograd),
// for tests.
//
// Backward (per ray, one pass): with g the output gradients and v_i = c_i.g_color + t_i g_depth
// + g_opacity, v_b = background.g_color, V = sum_i w_i v_i + T_end v_b (= color.g_color +
// depth g_depth + opacity g_opacity) and P_k = sum_{i<=k} w_i v_i:
//   dL/dsigma_k = dt_k (T_{k+1} v_k - (V - P_k)),   dL/dc_k = w_k g_color.
#pragma once

#include <torch/torch.h>

namespace nrlab::neural {

struct CompositeOptions {
  /// A ray stops once its transmittance is below this (0: never).
  double min_transmittance = 1e-4;
};

struct CompositeResult {
  torch::Tensor color;         ///< [R, 3]
  torch::Tensor opacity;       ///< [R]
  torch::Tensor depth;         ///< [R] (sum of w_i t_i: not normalized by the opacity)
  torch::Tensor samples_used;  ///< [R] int64: samples before early termination
};

/// Composites packed samples. sigma [N] (>= 0, after the density activation), rgb [N, 3],
/// t [N] (sample positions along the ray, for depth), dt [N] (segment lengths, >= 0),
/// rays [R, 2] int64 (first sample, sample count; samples of a ray are contiguous and ordered
/// front to back), background [R, 3] or [3] (no gradient). Gradients flow to sigma and rgb.
/// float32 or float64; every tensor on the CPU.
CompositeResult composite(const torch::Tensor& sigma, const torch::Tensor& rgb,
                          const torch::Tensor& t, const torch::Tensor& dt, const torch::Tensor& rays,
                          const torch::Tensor& background, const CompositeOptions& options = {});

/// The same from LibTorch ops, ray by ray, without early termination (slow; for tests).
CompositeResult composite_reference(const torch::Tensor& sigma, const torch::Tensor& rgb,
                                    const torch::Tensor& t, const torch::Tensor& dt,
                                    const torch::Tensor& rays, const torch::Tensor& background);

}  // namespace nrlab::neural
