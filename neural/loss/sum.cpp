// `sum`: a weighted sum of losses, sum_i weight_i loss_i(prediction, target) (3D Gaussian
// splatting's 0.8 L1 + 0.2 (1 - SSIM)). Each term is a loss map with its own `type` and keys
// and a `weight`.
#include <cmath>

#include "core/base/format.h"
#include "core/base/strings.h"
#include "neural/loss/loss.h"

namespace nrlab::neural {
namespace {

class SumLoss : public Loss {
 public:
  explicit SumLoss(std::vector<std::pair<double, LossPtr>> terms) : m_terms(std::move(terms)) {}
  torch::Tensor forward(const torch::Tensor& prediction, const torch::Tensor& target) override {
    check_loss_inputs(prediction, target, "sum");
    torch::Tensor total;
    for (const auto& [weight, loss] : m_terms) {
      const torch::Tensor term = weight * loss->forward(prediction, target).to(prediction.scalar_type());
      total = total.defined() ? total + term : term;
    }
    return total;
  }
  std::string to_string() const override {
    std::vector<std::string> parts;
    for (const auto& [weight, loss] : m_terms) parts.push_back(format("{} {}", weight, loss->to_string()));
    return "sum(" + join(parts, " + ") + ")";
  }
  std::string input_shape() const override {
    std::vector<std::string> parts;
    for (const auto& term : m_terms) parts.push_back(term.second->input_shape());
    return join(parts, "; ");
  }

 private:
  std::vector<std::pair<double, LossPtr>> m_terms;
};

}  // namespace

void register_sum_loss(LossRegistry& r) {
  r.add("sum", "weighted sum of losses (terms: [{type, weight, ...}])", [](const Config& cfg) {
    std::vector<std::pair<double, LossPtr>> terms;
    for (const Config& term : cfg.sequence("terms")) {
      const double weight = term.get<double>("weight", 1.0);
      if (!(weight >= 0) || !std::isfinite(weight))
        term.fail("weight", format("must be finite and >= 0, got {}", weight));
      terms.emplace_back(weight, create_loss(term));
    }
    if (terms.empty()) cfg.fail("terms", "needs at least one loss");
    return std::make_shared<SumLoss>(std::move(terms));
  });
}

}  // namespace nrlab::neural
