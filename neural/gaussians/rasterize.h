// 3D Gaussian splatting's rasterizer (Kerbl et al. 2023, gsplat's conventions): each Gaussian is
// projected with the EWA Jacobian to a 2D Gaussian, binned into 16x16-pixel tiles by its
// 3-sigma bounds, sorted by depth per tile and alpha-composited front to back. `rasterize` is
// the fused C++ path (rasterize_kernels.h: both cores, its own backward, deterministic);
// `rasterize_reference` computes the same image from plain LibTorch ops (autograd), for tests
// and as the benchmarks' baseline.
//
// The model, exactly (both paths follow it; the tests check one against the other):
//  - camera space: p = R m + t (OpenCV axes: x right, y down, z forward). A Gaussian whose
//    centre has z < near is culled (also one straddling the near plane: its centre decides).
//  - 3D covariance: S = M M^T, M = rot(q / |q|) diag(exp(log_scale)), q = (w, x, y, z).
//  - EWA Jacobian at (tx, ty, z), where tx = z clamp(x / z, -1.3 cx / fx, 1.3 (W - cx) / fx)
//    and ty likewise (the original's guard: Gaussians far outside the frustum get a bounded
//    footprint; the clamp passes no gradient when active):
//      J = [[fx / z, 0, -fx tx / z^2], [0, fy / z, -fy ty / z^2]]
//    2D covariance: V = J R S R^T J^T + low_pass I = [[a, b], [b, c]]; culled unless
//    det = a c - b^2 > 0. conic = (c, -b, a) / det.
//  - 2D mean (pixels, a pixel's centre at +0.5): (fx x / z + cx, fy y / z + cy).
//  - radius r = ceil(3 sqrt(lambda_max)), lambda_max = mid + sqrt(max(0.1, mid^2 - det)),
//    mid = (a + c) / 2; tiles [floor((mx - r) / 16), floor((mx + r) / 16)] in x (and y),
//    clamped to the image's tiles; culled when that range is empty.
//  - opacity o = sigmoid(opacity_logit).
//  - order: ascending z, ties by index.
//  - a pixel at (px, py) (its centre) sees the Gaussians whose tile range holds its tile,
//    in order; for each, d = (px - mx, py - my), power = -(A dx^2 + C dy^2) / 2 - B dx dy with
//    conic (A, B, C); skipped when power > 0; alpha = min(alpha_max, o exp(power)); skipped when
//    alpha < alpha_min; T' = T (1 - alpha); the pixel stops when T' < min_transmittance (this
//    Gaussian excluded); colour += T alpha c; T = T'. Output: colour + T background; alpha
//    1 - T. The clamp at alpha_max passes no gradient where it is active.
#pragma once

#include <torch/torch.h>

#include "neural/gaussians/splat_camera.h"

namespace nrlab::neural {

struct SplatOutput {
  torch::Tensor image;   ///< [H, W, 3]: composited colour over the background (differentiable)
  torch::Tensor alpha;   ///< [H, W]: accumulated opacity 1 - T (no gradient)
  torch::Tensor radii;   ///< [N] int32: the footprint radius in pixels, 0 for culled Gaussians
  int64_t tile_entries = 0;  ///< (Gaussian, tile) pairs rasterized
};

/// Renders N Gaussians. means [N, 3] world space; log_scales [N, 3]; quats [N, 4] (w, x, y, z),
/// any non-zero norm; opacity_logits [N]; colors [N, 3] (any values; the SH evaluation is
/// apart: gaussian_sh.h); background [3] (no gradient). All float32 (or all float64, for
/// gradient checks), contiguous, CPU. Gradients flow to means, log_scales, quats,
/// opacity_logits and colors. `mean2d_probe`, when defined ([N, 2], zeros, requires_grad), is
/// added to the 2D means so that its gradient is dL/d(2D mean) in pixels: what densification
/// accumulates. No NaN or Inf reaches the image or a gradient for finite inputs.
SplatOutput rasterize(const torch::Tensor& means, const torch::Tensor& log_scales,
                      const torch::Tensor& quats, const torch::Tensor& opacity_logits,
                      const torch::Tensor& colors, const torch::Tensor& background,
                      const SplatCamera& camera, const RasterOptions& options = {},
                      const torch::Tensor& mean2d_probe = {});

/// The same from LibTorch ops: every pixel against every visible Gaussian (memory N x H x W:
/// small scenes only), gradients by autograd.
SplatOutput rasterize_reference(const torch::Tensor& means, const torch::Tensor& log_scales,
                                const torch::Tensor& quats, const torch::Tensor& opacity_logits,
                                const torch::Tensor& colors, const torch::Tensor& background,
                                const SplatCamera& camera, const RasterOptions& options = {},
                                const torch::Tensor& mean2d_probe = {});

/// The checks both rasterizers make (shapes, one float dtype, CPU, a usable camera, options in
/// range): InternalError naming `who` otherwise.
void check_splat_inputs(const torch::Tensor& means, const torch::Tensor& log_scales,
                        const torch::Tensor& quats, const torch::Tensor& opacity_logits,
                        const torch::Tensor& colors, const torch::Tensor& background,
                        const SplatCamera& camera, const RasterOptions& options,
                        const torch::Tensor& mean2d_probe, const char* who);

/// Rotation matrices [N, 3, 3] of quaternions [N, 4] (w, x, y, z; any non-zero norm, also
/// one whose square underflows), differentiable (LibTorch ops).
torch::Tensor quaternion_rotations(const torch::Tensor& quats);

}  // namespace nrlab::neural
