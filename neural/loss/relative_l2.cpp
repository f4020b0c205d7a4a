// `relative_l2`: tiny-cuda-nn's RelativeL2 (NRC, Müller et al. 2021):
//   mean over elements of (p - t)^2 / (sg(p)^2 + epsilon),   epsilon = 0.01,
// sg = stop-gradient: the denominator uses the detached prediction, so the gradient is exactly
// 2 (p - t) / (p^2 + epsilon) / n, as tcnn writes it. Relative errors let dark and bright
// regions of an HDR signal train at the same rate without the target (noisy Monte Carlo
// estimates) in the denominator.
//
// Computed as ((p - t) / hypot(sg(p), sqrt(epsilon)))^2, which is the same value but never
// forms p^2, so predictions up to float32's range (1e30 and more) give a finite loss.
#include "core/base/format.h"
#include "neural/loss/loss.h"

namespace nrlab::neural {
namespace {

class RelativeL2Loss : public Loss {
 public:
  explicit RelativeL2Loss(double epsilon) : m_epsilon(epsilon) {}
  torch::Tensor forward(const torch::Tensor& prediction, const torch::Tensor& target) override {
    check_loss_inputs(prediction, target, "relative_l2");
    torch::Tensor scale = torch::hypot(prediction.detach(),
                                       torch::full({}, std::sqrt(m_epsilon), prediction.options()));
    return ((prediction - target) / scale).square().mean();
  }
  std::string to_string() const override { return format("relative_l2(epsilon={})", m_epsilon); }

 private:
  double m_epsilon;
};

}  // namespace

void register_relative_l2_loss(LossRegistry& r) {
  r.add("relative_l2", "tcnn's RelativeL2: (p - t)^2 / (sg(p)^2 + 0.01)", [](const Config& cfg) {
    const double epsilon = cfg.get<double>("epsilon", 0.01);
    if (!(epsilon > 0) || !std::isfinite(epsilon))
      cfg.fail("epsilon", format("must be positive and finite, got {}", epsilon));
    return std::make_shared<RelativeL2Loss>(epsilon);
  });
}

}  // namespace nrlab::neural
