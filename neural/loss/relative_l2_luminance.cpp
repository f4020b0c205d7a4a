// `relative_l2_luminance`: tiny-cuda-nn's RelativeL2Luminance (losses/relative_l2_luminance.h):
//   mean over elements of (p - t)^2 / (L^2 + epsilon),   epsilon = 0.01,
//   L = 0.299 r + 0.587 g + 0.114 b   of the detached prediction of the element's pixel
// (Rec. 601 luma weights, as tcnn). Every channel of a pixel shares its denominator, so a
// colour's channels are weighted alike. Like tcnn, with 6 or more channels the luminance is
// that of (c0 + c3, c1 + c4, c2 + c5) (NRC's two-part radiance); further channels are weighted
// by it too. The gradient is exactly 2 (p - t) / (L^2 + epsilon) / n.
// Computed as ((p - t) / hypot(L, sqrt(epsilon)))^2 (no overflow of L^2).
#include "core/base/check.h"
#include "core/base/format.h"
#include "neural/loss/loss.h"

namespace nrlab::neural {
namespace {

class RelativeL2LuminanceLoss : public Loss {
 public:
  explicit RelativeL2LuminanceLoss(double epsilon) : m_epsilon(epsilon) {}
  torch::Tensor forward(const torch::Tensor& prediction, const torch::Tensor& target) override {
    check_loss_inputs(prediction, target, "relative_l2_luminance");
    NR_CHECK_MSG(prediction.dim() >= 1 && prediction.size(-1) >= 3,
                 "relative_l2_luminance loss: the last dimension holds colour channels (>= 3), "
                 "got shape {}",
                 format("{}", prediction.sizes()));
    // 1. RGB of the detached prediction, [..., 3] (plus the second triple with >= 6 channels).
    torch::Tensor p = prediction.detach();
    torch::Tensor rgb = p.narrow(-1, 0, 3);
    if (p.size(-1) >= 6) rgb = rgb + p.narrow(-1, 3, 3);
    // 2. Luminance per pixel, [..., 1], and the per-pixel scale sqrt(L^2 + epsilon).
    torch::Tensor lum =
        0.299 * rgb.select(-1, 0) + 0.587 * rgb.select(-1, 1) + 0.114 * rgb.select(-1, 2);
    torch::Tensor scale =
        torch::hypot(lum, torch::full({}, std::sqrt(m_epsilon), p.options())).unsqueeze(-1);
    // 3. Relative squared error of every channel.
    return ((prediction - target) / scale).square().mean();
  }
  std::string to_string() const override {
    return format("relative_l2_luminance(epsilon={})", m_epsilon);
  }
  std::string input_shape() const override { return "[..., C] with C >= 3 colour channels"; }

 private:
  double m_epsilon;
};

}  // namespace

void register_relative_l2_luminance_loss(LossRegistry& r) {
  r.add("relative_l2_luminance", "tcnn's RelativeL2Luminance: (p - t)^2 / (lum(sg(p))^2 + 0.01)",
        [](const Config& cfg) {
          const double epsilon = cfg.get<double>("epsilon", 0.01);
          if (!(epsilon > 0) || !std::isfinite(epsilon))
            cfg.fail("epsilon", format("must be positive and finite, got {}", epsilon));
          return std::make_shared<RelativeL2LuminanceLoss>(epsilon);
        });
}

}  // namespace nrlab::neural
