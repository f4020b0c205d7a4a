#include "neural/encoding/contraction.h"

namespace nrlab::neural {

std::string to_string(ContractionNorm norm) {
  return norm == ContractionNorm::L2 ? "l2" : "linf";
}

torch::Tensor contract_mipnerf360(const torch::Tensor& x, ContractionNorm norm) {
  // The outer branch sees ||x|| clamped to >= 1: where it is not selected it must still have
  // finite values and gradients (torch::where back-propagates 0 * branch gradient, and
  // 0 * inf is NaN). For L2 the clamp acts on the squared norm, so sqrt never sees 0.
  torch::Tensor inside, r_outer;
  if (norm == ContractionNorm::L2) {
    torch::Tensor r2 = (x * x).sum(1, /*keepdim=*/true);
    inside = r2 <= 1.0;
    r_outer = torch::sqrt(r2.clamp_min(1.0));
  } else {
    torch::Tensor r = x.abs().amax(1, /*keepdim=*/true);
    inside = r <= 1.0;
    r_outer = r.clamp_min(1.0);
  }
  torch::Tensor outer = (2.0 - 1.0 / r_outer) * (x / r_outer);
  return torch::where(inside, x, outer);
}

torch::Tensor contract_log(const torch::Tensor& x) {
  // sign(x) * log1p(|x|) would have a zero gradient at x = 0 (abs' = sign = 0 there); the two
  // one-sided branches give the true derivative 1 at 0 and never evaluate log1p below 0.
  torch::Tensor positive = torch::log1p(x.clamp_min(0.0));
  torch::Tensor negative = -torch::log1p((-x).clamp_min(0.0));
  return torch::where(x >= 0, positive, negative);
}

}  // namespace nrlab::neural
