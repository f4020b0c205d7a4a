#include "neural/loss/ssim.h"

#include "core/base/check.h"
#include "core/base/format.h"

namespace nrlab::neural {

torch::Tensor ssim(const torch::Tensor& a, const torch::Tensor& b, const SsimOptions& options) {
  NR_CHECK_MSG(a.sizes() == b.sizes() && (a.dim() == 3 || a.dim() == 4),
               "ssim: expected two images of the same shape [B?, H, W, C], got {} and {}",
               format("{}", a.sizes()), format("{}", b.sizes()));
  NR_CHECK(options.window, >=, 1);
  NR_CHECK(options.sigma, >, 0.0);
  NR_CHECK(options.k1, >, 0.0);
  NR_CHECK(options.k2, >, 0.0);
  NR_CHECK(options.dynamic_range, >, 0.0);
  const int64_t win = options.window;
  // 1. [B, H, W, C] float64 -> [B * C, 1, H, W] planes.
  auto planes = [](const torch::Tensor& t) {
    torch::Tensor x = (t.dim() == 3 ? t.unsqueeze(0) : t).to(torch::kFloat64);
    x = x.permute({0, 3, 1, 2});
    return x.reshape({-1, 1, x.size(2), x.size(3)});
  };
  torch::Tensor pa = planes(a), pb = planes(b);
  NR_CHECK_MSG(pa.size(2) >= win && pa.size(3) >= win,
               "ssim: image {}x{} is smaller than the {}x{} window", pa.size(3), pa.size(2), win,
               win);
  // 2. The normalized Gaussian window, the outer product of the normalized 1-D one.
  torch::Tensor d = torch::arange(win, torch::kFloat64) - 0.5 * static_cast<double>(win - 1);
  torch::Tensor g = torch::exp(-d * d / (2.0 * options.sigma * options.sigma));
  g = g / g.sum();
  torch::Tensor window = torch::outer(g, g).reshape({1, 1, win, win});
  // 3. Local moments E[a], E[b], E[a^2], E[b^2], E[ab] in one 'valid' convolution.
  const int64_t n = pa.size(0);
  std::vector<torch::Tensor> moments =
      torch::conv2d(torch::cat({pa, pb, pa * pa, pb * pb, pa * pb}, 0), window).split(n, 0);
  const torch::Tensor &mu_a = moments[0], &mu_b = moments[1];
  torch::Tensor var_a = moments[2] - mu_a * mu_a;
  torch::Tensor var_b = moments[3] - mu_b * mu_b;
  torch::Tensor cov = moments[4] - mu_a * mu_b;
  // 4. The SSIM map and its mean.
  const double c1 = std::pow(options.k1 * options.dynamic_range, 2);
  const double c2 = std::pow(options.k2 * options.dynamic_range, 2);
  torch::Tensor map = ((2.0 * mu_a * mu_b + c1) * (2.0 * cov + c2)) /
                      ((mu_a * mu_a + mu_b * mu_b + c1) * (var_a + var_b + c2));
  return map.mean();
}

}  // namespace nrlab::neural
