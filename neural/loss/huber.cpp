// `huber`: mean of 0.5 d^2 for |d| <= delta, delta (|d| - 0.5 delta) beyond (d = p - t), as
// torch::huber_loss: quadratic near 0, linear for outliers (a firefly pulls with at most delta).
#include "core/base/format.h"
#include "neural/loss/loss.h"

namespace nrlab::neural {
namespace {

class HuberLoss : public Loss {
 public:
  explicit HuberLoss(double delta) : m_delta(delta) {}
  torch::Tensor forward(const torch::Tensor& prediction, const torch::Tensor& target) override {
    check_loss_inputs(prediction, target, "huber");
    torch::Tensor d = (prediction - target).abs();
    // Both branches are finite everywhere, so where() back-propagates no NaN.
    torch::Tensor quadratic = 0.5 * d.square();
    torch::Tensor linear = m_delta * (d - 0.5 * m_delta);
    return torch::where(d <= m_delta, quadratic, linear).mean();
  }
  std::string to_string() const override { return format("huber(delta={})", m_delta); }

 private:
  double m_delta;
};

}  // namespace

void register_huber_loss(LossRegistry& r) {
  r.add("huber", "quadratic below delta, linear above", [](const Config& cfg) {
    const double delta = cfg.get<double>("delta", 1.0);
    if (!(delta > 0) || !std::isfinite(delta))
      cfg.fail("delta", format("must be positive and finite, got {}", delta));
    return std::make_shared<HuberLoss>(delta);
  });
}

}  // namespace nrlab::neural
