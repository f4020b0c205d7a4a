// `l2`: mean (prediction - target)^2. In float32 an error above ~1.8e19 squares to inf (the
// value); the gradient 2 (p - t) / n stays finite.
#include "neural/loss/loss.h"

namespace nrlab::neural {
namespace {

class L2Loss : public Loss {
 public:
  torch::Tensor forward(const torch::Tensor& prediction, const torch::Tensor& target) override {
    check_loss_inputs(prediction, target, "l2");
    return (prediction - target).square().mean();
  }
  std::string to_string() const override { return "l2"; }
};

}  // namespace

void register_l2_loss(LossRegistry& r) {
  r.add("l2", "mean squared error", [](const Config&) { return std::make_shared<L2Loss>(); });
}

}  // namespace nrlab::neural
