// rasterize_reference: the rasterizer's model (rasterize.h's file comment) from dense LibTorch
// ops, every pixel against every visible Gaussian, gradients by autograd. Tests compare the
// fused path with it; benchmarks use it as the baseline.
//
// NaN discipline: culled Gaussians still run through every per-Gaussian formula (the tensors
// are dense over N), and autograd sends them 0 * (local derivative). That is NaN where a local
// derivative is infinite (1 / z at z = 0, 1 / det at det = 0, exp of a large power), so the
// *inputs* of such formulas are replaced by harmless values where they would be culled or
// skipped; masking only the outputs would leak NaN into the gradients.
#include <cmath>
#include <limits>
#include <vector>

#include "core/base/check.h"
#include "neural/gaussians/rasterize.h"
#include "neural/interop.h"

namespace nrlab::neural {

torch::Tensor quaternion_rotations(const torch::Tensor& quats) {
  // Divide by the largest component first: |q| itself underflows for |q| ~ 1e-20 in float32
  // (its square is subnormal). q / |q| does not depend on that factor, so it needs no gradient.
  const torch::Tensor q_scaled = quats / quats.abs().amax(1, true).detach();
  const torch::Tensor q = q_scaled / torch::sqrt((q_scaled * q_scaled).sum(1, true));
  const torch::Tensor w = q.select(1, 0), x = q.select(1, 1), y = q.select(1, 2),
                      z = q.select(1, 3);
  return torch::stack({1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y),
                       2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x),
                       2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)},
                      1)
      .view({-1, 3, 3});
}

namespace {

/// The per-Gaussian result of projecting all N Gaussians (dense over N).
struct Projection {
  torch::Tensor mean2d;   ///< [N, 2] pixels, differentiable (mean2d_probe added)
  torch::Tensor conic;    ///< [N, 3] (A, B, C) of the inverse 2D covariance, differentiable
  torch::Tensor depth;    ///< [N] camera-space z (no gradient)
  torch::Tensor visible;  ///< [N] bool: not culled
  torch::Tensor radius;   ///< [N] int32, 0 where culled
  torch::Tensor tile_lo;  ///< [N, 2] int64 (x, y): first tile of the range, clamped to the image
  torch::Tensor tile_hi;  ///< [N, 2] int64: last tile of the range (inclusive), clamped
  int64_t tile_entries = 0;
};

/// A [rows, cols] tensor of `values` (row-major) in dtype `like`.
torch::Tensor constant(const double* values, int64_t rows, int64_t cols,
                       const torch::Tensor& like) {
  std::vector<double> v(values, values + rows * cols);
  return torch::tensor(v, torch::TensorOptions().dtype(torch::kFloat64))
      .view({rows, cols})
      .to(like.scalar_type());
}

/// Projects every Gaussian: the EWA 2D covariance and its conic, the 2D mean, the radius, the
/// tile range and the culling decisions of the model.
Projection project(const torch::Tensor& means, const torch::Tensor& log_scales,
                   const torch::Tensor& quats, const SplatCamera& camera,
                   const RasterOptions& options, const torch::Tensor& mean2d_probe) {
  const int64_t n = means.size(0);
  const torch::Tensor rotation = constant(camera.rotation.data(), 3, 3, means);
  const torch::Tensor translation = constant(camera.translation.data(), 1, 3, means);

  // Camera space; the centre's z decides near-plane culling. Culled centres are moved to
  // (0, 0, 1) so that 1 / z and the Jacobian stay finite for them.
  const torch::Tensor p_raw = torch::matmul(means, rotation.t()) + translation;
  Projection out;
  out.depth = p_raw.select(1, 2).detach();
  const torch::Tensor in_front = out.depth >= options.near;  // false for NaN too
  const double safe[3] = {0, 0, 1};
  const torch::Tensor p = torch::where(in_front.unsqueeze(1), p_raw, constant(safe, 1, 3, means));
  const torch::Tensor x = p.select(1, 0), y = p.select(1, 1), z = p.select(1, 2);

  // EWA Jacobian at the frustum-clamped (tx, ty): clamp passes no gradient where active.
  const double fx = camera.fx, fy = camera.fy;
  const torch::Tensor tx =
      z * torch::clamp(x / z, -1.3 * camera.cx / fx, 1.3 * (camera.width - camera.cx) / fx);
  const torch::Tensor ty =
      z * torch::clamp(y / z, -1.3 * camera.cy / fy, 1.3 * (camera.height - camera.cy) / fy);
  const torch::Tensor zero = torch::zeros_like(z);
  const torch::Tensor jacobian =
      torch::stack({fx / z, zero, -fx * tx / (z * z), zero, fy / z, -fy * ty / (z * z)}, 1)
          .view({n, 2, 3});

  // V = J R_cam M M^T R_cam^T J^T + low_pass I with M = rot(q) diag(exp(log_scale)); T = J R M.
  const torch::Tensor m = quaternion_rotations(quats) * torch::exp(log_scales).unsqueeze(1);
  const torch::Tensor t = torch::matmul(torch::matmul(jacobian, rotation), m);  // [N, 2, 3]
  const torch::Tensor t0 = t.select(1, 0), t1 = t.select(1, 1);
  const torch::Tensor a = (t0 * t0).sum(1) + options.low_pass;
  const torch::Tensor b = (t0 * t1).sum(1);
  const torch::Tensor c = (t1 * t1).sum(1) + options.low_pass;
  const torch::Tensor det = a * c - b * b;
  const torch::Tensor det_ok = (det > 0).detach();
  const torch::Tensor det_safe = torch::where(det_ok, det, torch::ones_like(det));
  out.conic = torch::stack({c / det_safe, -b / det_safe, a / det_safe}, 1);

  // 2D mean (pixels), plus the probe whose gradient is dL/d(2D mean).
  out.mean2d = torch::stack({fx * x / z + camera.cx, fy * y / z + camera.cy}, 1);
  if (mean2d_probe.defined()) out.mean2d = out.mean2d + mean2d_probe;

  // Radius and tile range: integer decisions, no gradient.
  torch::NoGradGuard no_grad;
  const torch::Tensor mid = 0.5 * (a + c);
  const torch::Tensor lambda_max = mid + torch::sqrt(torch::clamp_min(mid * mid - det, 0.1));
  const torch::Tensor radius = torch::ceil(3 * torch::sqrt(lambda_max));
  const torch::Tensor centre = out.mean2d.detach();
  const int64_t n_tiles[2] = {(camera.width + kSplatTile - 1) / kSplatTile,
                              (camera.height + kSplatTile - 1) / kSplatTile};
  torch::Tensor lo[2], hi[2];
  torch::Tensor nonempty = torch::ones_like(in_front);
  for (int axis = 0; axis < 2; ++axis) {
    const torch::Tensor mc = centre.select(1, axis);
    // Clamped in floating point first: a huge footprint must not overflow the integer cast.
    const double last = static_cast<double>(n_tiles[axis] - 1);
    lo[axis] = torch::clamp(torch::floor((mc - radius) / kSplatTile), 0.0, last + 1);
    hi[axis] = torch::clamp(torch::floor((mc + radius) / kSplatTile), -1.0, last);
    nonempty = nonempty & (lo[axis] <= hi[axis]);
  }
  out.visible = in_front & det_ok & nonempty;
  const torch::Tensor none = torch::zeros_like(radius);
  for (int axis = 0; axis < 2; ++axis) {
    lo[axis] = torch::where(out.visible, lo[axis], none).to(torch::kInt64);
    hi[axis] = torch::where(out.visible, hi[axis], none - 1).to(torch::kInt64);
  }
  out.tile_lo = torch::stack({lo[0], lo[1]}, 1);
  out.tile_hi = torch::stack({hi[0], hi[1]}, 1);
  out.tile_entries = ((hi[0] - lo[0] + 1) * (hi[1] - lo[1] + 1)).sum().item<int64_t>();
  const double int_max = static_cast<double>(std::numeric_limits<int32_t>::max());
  out.radius =
      torch::where(out.visible, torch::clamp_max(radius, int_max), none).to(torch::kInt32);
  return out;
}

}  // namespace

SplatOutput rasterize_reference(const torch::Tensor& means, const torch::Tensor& log_scales,
                                const torch::Tensor& quats, const torch::Tensor& opacity_logits,
                                const torch::Tensor& colors, const torch::Tensor& background,
                                const SplatCamera& camera, const RasterOptions& options,
                                const torch::Tensor& mean2d_probe) {
  check_splat_inputs(means, log_scales, quats, opacity_logits, colors, background, camera, options,
                     mean2d_probe, "rasterize_reference");
  const Projection proj = project(means, log_scales, quats, camera, options, mean2d_probe);
  const int64_t h = camera.height, w = camera.width;

  // The visible Gaussians front to back: ascending z, ties by index (a stable sort of the
  // indices, which nonzero() lists ascending).
  const torch::Tensor ids = proj.visible.nonzero().select(1, 0);
  const torch::Tensor order =
      std::get<1>(torch::sort(proj.depth.index_select(0, ids), /*stable=*/true, 0, false));
  const torch::Tensor sorted = ids.index_select(0, order);
  const int64_t n_vis = sorted.numel();
  const torch::Tensor mean2d = proj.mean2d.index_select(0, sorted);
  const torch::Tensor conic = proj.conic.index_select(0, sorted);
  const torch::Tensor opacity = torch::sigmoid(opacity_logits).index_select(0, sorted);
  const torch::Tensor rgb = colors.index_select(0, sorted);
  const torch::Tensor lo = proj.tile_lo.index_select(0, sorted);
  const torch::Tensor hi = proj.tile_hi.index_select(0, sorted);

  // Offsets from each Gaussian's 2D mean to the pixel centres: dx [M, 1, W], dy [M, H, 1].
  const auto real = means.options();
  const auto index = torch::TensorOptions().dtype(torch::kInt64);
  const torch::Tensor dx = (torch::arange(w, real) + 0.5).view({1, 1, w}) -
                           mean2d.select(1, 0).view({n_vis, 1, 1});
  const torch::Tensor dy = (torch::arange(h, real) + 0.5).view({1, h, 1}) -
                           mean2d.select(1, 1).view({n_vis, 1, 1});
  const torch::Tensor power = -0.5 * (conic.select(1, 0).view({n_vis, 1, 1}) * dx * dx +
                                      conic.select(1, 2).view({n_vis, 1, 1}) * dy * dy) -
                              conic.select(1, 1).view({n_vis, 1, 1}) * dx * dy;

  // A pixel sees a Gaussian when its tile is in the Gaussian's tile range; power > 0 is
  // skipped (its exp is masked before it is taken: a large exp would poison the gradients).
  const torch::Tensor tile_x = torch::div(torch::arange(w, index), kSplatTile, "floor");
  const torch::Tensor tile_y = torch::div(torch::arange(h, index), kSplatTile, "floor");
  const torch::Tensor in_x = (lo.select(1, 0).view({n_vis, 1, 1}) <= tile_x.view({1, 1, w})) &
                             (tile_x.view({1, 1, w}) <= hi.select(1, 0).view({n_vis, 1, 1}));
  const torch::Tensor in_y = (lo.select(1, 1).view({n_vis, 1, 1}) <= tile_y.view({1, h, 1})) &
                             (tile_y.view({1, h, 1}) <= hi.select(1, 1).view({n_vis, 1, 1}));
  const torch::Tensor sees = in_x & in_y & (power <= 0).detach();
  const torch::Tensor power_safe = torch::where(sees, power, torch::zeros_like(power));

  // alpha = min(alpha_max, o exp(power)) (no gradient where clamped); below alpha_min skipped.
  const torch::Tensor alpha_clamped =
      torch::clamp_max(opacity.view({n_vis, 1, 1}) * torch::exp(power_safe), options.alpha_max);
  const torch::Tensor hit = sees & (alpha_clamped >= options.alpha_min).detach();
  const torch::Tensor alpha = torch::where(hit, alpha_clamped, torch::zeros_like(alpha_clamped));

  // Termination: the inclusive transmittance only decreases, so a Gaussian counts iff the
  // product of (1 - alpha) up to and including it is still >= min_transmittance.
  torch::Tensor counts;
  {
    torch::NoGradGuard no_grad;
    counts = torch::cumprod(1 - alpha, 0) >= options.min_transmittance;
  }
  const torch::Tensor alpha_used = torch::where(counts, alpha, torch::zeros_like(alpha));

  // Front-to-back compositing: T before each Gaussian, and the final T (M + 1 entries, so that
  // M = 0 works).
  const torch::Tensor transmittance =
      torch::cat({torch::ones({1, h, w}, real), torch::cumprod(1 - alpha_used, 0)}, 0);
  const torch::Tensor weights = alpha_used * transmittance.slice(0, 0, n_vis);
  const torch::Tensor t_final = transmittance.select(0, n_vis);

  SplatOutput out;
  out.image = torch::einsum("mhw,mc->hwc", {weights, rgb}) +
              t_final.unsqueeze(2) * background.detach().view({1, 1, 3});
  out.alpha = (1 - t_final).detach();
  out.radii = proj.radius;
  out.tile_entries = proj.tile_entries;
  return out;
}

}  // namespace nrlab::neural
