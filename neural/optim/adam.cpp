// Adam (Kingma and Ba 2015) with tiny-cuda-nn's defaults (betas 0.9 / 0.99, epsilon 1e-15),
// L2 regularization added to the gradient, and row-lazy updates for grid tables.
#include <cmath>

#include "core/base/check.h"
#include "core/base/parallel.h"
#include "neural/optim/adam_kernels.h"
#include "neural/optim/optimizer.h"

namespace nrlab::neural {

namespace {

struct AdamSettings {
  double beta1 = 0.9, beta2 = 0.99, epsilon = 1e-15;
};

class Adam final : public Optimizer {
 public:
  Adam(std::vector<ParamGroup> groups, std::vector<GroupSettings> settings, AdamSettings adam)
      : Optimizer(std::move(groups), std::move(settings)), m_adam(adam) {
    m_m = &add_state("adam_m");
    m_v = &add_state("adam_v");
  }

  void step(const std::vector<double>& factors) override {
    NR_CHECK(factors.size(), ==, m_groups.size());
    ++m_steps;
    const double t = static_cast<double>(m_steps);
    // Bias corrections of the first and second moments (the global step: lazily updated rows
    // share it, as in tiny-cuda-nn).
    const double c1 = 1.0 - std::pow(m_adam.beta1, t);
    const double c2 = 1.0 - std::pow(m_adam.beta2, t);
    for (size_t g = 0; g < m_groups.size(); ++g) {
      const GroupSettings& s = m_settings[g];
      const auto lr = static_cast<float>(s.lr * factors[g] * std::sqrt(c2) / c1);
      for (size_t i = 0; i < m_groups[g].params.size(); ++i) {
        torch::Tensor& p = m_groups[g].params[i];
        if (!p.grad().defined()) continue;
        update(p, p.grad().contiguous(), (*m_m)[g][i], (*m_v)[g][i], lr,
               static_cast<float>(s.weight_decay), s.sparse);
      }
    }
  }

  std::string to_string() const override {
    return format("Adam(beta1 {}, beta2 {}, epsilon {:g})", m_adam.beta1, m_adam.beta2,
                  m_adam.epsilon);
  }

 private:
  /// One fused pass over a parameter: moments, bias-corrected step, L2 term. `lr` already
  /// contains the bias corrections: p -= lr * m / (sqrt(v) + epsilon * sqrt(c2)), which equals
  /// the textbook lr * m_hat / (sqrt(v_hat) + epsilon).
  void update(torch::Tensor& p, const torch::Tensor& grad, torch::Tensor& m_t, torch::Tensor& v_t,
              float lr, float weight_decay, bool sparse) const {
    float* param = p.data_ptr<float>();
    const float* gr = grad.data_ptr<float>();
    float* m = m_t.data_ptr<float>();
    float* v = v_t.data_ptr<float>();
    const double c2 = 1.0 - std::pow(m_adam.beta2, static_cast<double>(m_steps));
    AdamCoefficients c;
    c.lr = lr;
    c.beta1 = static_cast<float>(m_adam.beta1);
    c.beta2 = static_cast<float>(m_adam.beta2);
    c.epsilon = static_cast<float>(m_adam.epsilon * std::sqrt(c2));
    c.weight_decay = weight_decay;
    // Row-lazy for grid tables: rows (entries) no sample touched keep value and moments.
    const int64_t row = (sparse && p.dim() >= 2) ? p.numel() / std::max<int64_t>(1, p.size(0)) : 0;
    if (row > 0) {
      parallel_for(p.size(0), std::max<int64_t>(1, (1 << 14) / row), [&](int64_t b, int64_t e, int) {
        adam_update_rows(param, gr, m, v, b, e, row, c);
      });
    } else {
      parallel_for(p.numel(), 1 << 14, [&](int64_t b, int64_t e, int) {
        adam_update(param, gr, m, v, b, e, c);
      });
    }
  }

  AdamSettings m_adam;
  std::vector<std::vector<torch::Tensor>>* m_m = nullptr;
  std::vector<std::vector<torch::Tensor>>* m_v = nullptr;
};

/// Plain SGD with optional momentum (a baseline for ablations).
class Sgd final : public Optimizer {
 public:
  Sgd(std::vector<ParamGroup> groups, std::vector<GroupSettings> settings, double momentum)
      : Optimizer(std::move(groups), std::move(settings)), m_momentum(momentum) {
    m_velocity = &add_state("sgd_velocity");
  }

  void step(const std::vector<double>& factors) override {
    NR_CHECK(factors.size(), ==, m_groups.size());
    ++m_steps;
    for (size_t g = 0; g < m_groups.size(); ++g) {
      const GroupSettings& s = m_settings[g];
      const auto lr = static_cast<float>(s.lr * factors[g]);
      const auto wd = static_cast<float>(s.weight_decay);
      const auto mu = static_cast<float>(m_momentum);
      for (size_t i = 0; i < m_groups[g].params.size(); ++i) {
        torch::Tensor& p = m_groups[g].params[i];
        if (!p.grad().defined()) continue;
        torch::Tensor grad = p.grad().contiguous();
        float* param = p.data_ptr<float>();
        const float* gr = grad.data_ptr<float>();
        float* vel = (*m_velocity)[g][i].data_ptr<float>();
        for_each_updated_range(p, gr, s.sparse, [&](int64_t begin, int64_t end) {
          for (int64_t k = begin; k < end; ++k) {
            vel[k] = mu * vel[k] + gr[k] + wd * param[k];
            param[k] -= lr * vel[k];
          }
        });
      }
    }
  }

  std::string to_string() const override { return format("SGD(momentum {})", m_momentum); }

 private:
  double m_momentum;
  std::vector<std::vector<torch::Tensor>>* m_velocity = nullptr;
};

}  // namespace

void register_adam_optimizer(OptimizerRegistry& r) {
  r.add("adam", "Adam with per-group learning rates, L2 and row-lazy grid updates",
        [](const Config& cfg, const std::vector<ParamGroupInfo>& groups) -> OptimizerBuilder {
          AdamSettings a;
          auto betas = cfg.get<std::array<double, 2>>("betas", {0.9, 0.99});
          a.beta1 = betas[0];
          a.beta2 = betas[1];
          if (!(a.beta1 >= 0 && a.beta1 < 1 && a.beta2 >= 0 && a.beta2 < 1))
            cfg.fail("betas", "both betas must be in [0, 1)");
          a.epsilon = cfg.get<double>("epsilon", 1e-15);
          if (!(a.epsilon >= 0)) cfg.fail("epsilon", "must be >= 0");
          const auto settings = read_group_settings(cfg, groups);
          return [a, settings](std::vector<ParamGroup> params) -> std::unique_ptr<Optimizer> {
            return std::make_unique<Adam>(std::move(params), settings, a);
          };
        });
}

void register_sgd_optimizer(OptimizerRegistry& r) {
  r.add("sgd", "stochastic gradient descent with momentum",
        [](const Config& cfg, const std::vector<ParamGroupInfo>& groups) -> OptimizerBuilder {
          double momentum = cfg.get<double>("momentum", 0.0);
          if (!(momentum >= 0 && momentum < 1)) cfg.fail("momentum", "must be in [0, 1)");
          const auto settings = read_group_settings(cfg, groups);
          return [momentum, settings](std::vector<ParamGroup> params) -> std::unique_ptr<Optimizer> {
            return std::make_unique<Sgd>(std::move(params), settings, momentum);
          };
        });
}

}  // namespace nrlab::neural
