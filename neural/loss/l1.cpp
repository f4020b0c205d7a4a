// `l1`: mean |prediction - target| (gradient sign(p - t) / n, 0 where they are equal).
#include "neural/loss/loss.h"

namespace nrlab::neural {
namespace {

class L1Loss : public Loss {
 public:
  torch::Tensor forward(const torch::Tensor& prediction, const torch::Tensor& target) override {
    check_loss_inputs(prediction, target, "l1");
    return (prediction - target).abs().mean();
  }
  std::string to_string() const override { return "l1"; }
};

}  // namespace

void register_l1_loss(LossRegistry& r) {
  r.add("l1", "mean absolute error", [](const Config&) { return std::make_shared<L1Loss>(); });
}

}  // namespace nrlab::neural
