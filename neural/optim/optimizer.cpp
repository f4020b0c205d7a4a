#include "neural/optim/optimizer.h"

#include <cmath>

#include "core/base/error.h"
#include "core/base/parallel.h"

namespace nrlab::neural {

Optimizer::Optimizer(std::vector<ParamGroup> groups, std::vector<GroupSettings> settings)
    : m_groups(std::move(groups)), m_settings(std::move(settings)) {
  NR_CHECK(m_groups.size(), ==, m_settings.size());
  for (const auto& g : m_groups)
    for (const auto& p : g.params) {
      NR_CHECK_MSG(p.scalar_type() == torch::kFloat32 && p.is_contiguous() && p.device().is_cpu(),
                   "optimizer parameters must be contiguous float32 CPU tensors (group '{}')",
                   g.name);
    }
}

void Optimizer::zero_grad() {
  for (auto& g : m_groups)
    for (auto& p : g.params)
      if (p.grad().defined()) p.mutable_grad().zero_();
}

std::vector<std::vector<torch::Tensor>>& Optimizer::add_state(const std::string& name) {
  std::vector<std::vector<torch::Tensor>> per_group;
  for (const auto& g : m_groups) {
    std::vector<torch::Tensor> per_param;
    for (const auto& p : g.params) per_param.push_back(torch::zeros_like(p));
    per_group.push_back(std::move(per_param));
  }
  m_state.emplace_back(name, std::move(per_group));
  return m_state.back().second;
}

std::vector<std::pair<std::string, torch::Tensor>> Optimizer::state() const {
  std::vector<std::pair<std::string, torch::Tensor>> out;
  out.emplace_back("steps", torch::tensor({m_steps}, torch::kInt64));
  for (const auto& [name, per_group] : m_state)
    for (size_t g = 0; g < per_group.size(); ++g)
      for (size_t i = 0; i < per_group[g].size(); ++i)
        out.emplace_back(format("{}.{}.{}", name, m_groups[g].name, i), per_group[g][i]);
  return out;
}

void Optimizer::load_state(const std::vector<std::pair<std::string, torch::Tensor>>& state,
                           const std::string& source) {
  auto find = [&](const std::string& key) -> const torch::Tensor& {
    for (const auto& [k, t] : state)
      if (k == key) return t;
    throw InputError(source, format("optimizer state '{}' is missing (a checkpoint of another"
                                    " optimizer or model?)", key));
  };
  m_steps = find("steps").item<int64_t>();
  for (auto& [name, per_group] : m_state)
    for (size_t g = 0; g < per_group.size(); ++g)
      for (size_t i = 0; i < per_group[g].size(); ++i) {
        std::string key = format("{}.{}.{}", name, m_groups[g].name, i);
        const torch::Tensor& t = find(key);
        if (t.sizes() != per_group[g][i].sizes())
          throw InputError(source, format("optimizer state '{}' has shape {}, expected {}", key,
                                          t.sizes(), per_group[g][i].sizes()));
        torch::NoGradGuard no_grad;
        per_group[g][i].copy_(t);
      }
}

std::vector<GroupSettings> read_group_settings(const Config& cfg,
                                               const std::vector<ParamGroup>& groups) {
  const double lr = cfg.get<double>("lr", 1e-2);
  if (!(lr > 0)) cfg.fail("lr", format("the learning rate must be > 0, got {}", lr));
  const double weight_decay = cfg.get<double>("weight_decay", 0.0);
  if (!(weight_decay >= 0)) cfg.fail("weight_decay", "must be >= 0");
  const bool sparse_grid = cfg.get<bool>("sparse_grid", true);
  Config per_group = cfg.child("groups");
  std::vector<std::string> names;
  for (const auto& g : groups) names.push_back(g.name);
  for (const auto& key : per_group.keys())
    if (std::find(names.begin(), names.end(), key) == names.end())
      per_group.fail(key, format("this method has no parameter group '{}'{}; its groups: {}", key,
                                 did_you_mean(key, names), join(names, ", ")));
  std::vector<GroupSettings> out;
  for (const auto& g : groups) {
    GroupSettings s;
    s.lr = lr;
    // L2 regularization pulls every entry of a grid towards zero, including the many rows
    // no sample touches; like instant-ngp, grids get none unless asked explicitly.
    s.weight_decay = g.is_grid ? 0.0 : weight_decay;
    s.sparse = g.is_grid && sparse_grid;
    if (per_group.has(g.name)) {
      Config c = per_group.child(g.name);
      s.lr = c.get<double>("lr", s.lr);
      if (!(s.lr > 0)) c.fail("lr", "the learning rate must be > 0");
      s.weight_decay = c.get<double>("weight_decay", s.weight_decay);
      if (!(s.weight_decay >= 0)) c.fail("weight_decay", "must be >= 0");
      s.sparse = c.get<bool>("sparse", s.sparse);
    }
    out.push_back(s);
  }
  return out;
}

const OptimizerRegistry& optimizers() {
  static const OptimizerRegistry registry = [] {
    OptimizerRegistry r("optimizer");
    register_adam_optimizer(r);
    register_sgd_optimizer(r);
    return r;
  }();
  return registry;
}

std::unique_ptr<Optimizer> create_optimizer(const Config& cfg, std::vector<ParamGroup> groups) {
  const std::string type = cfg.get<std::string>("type", "adam");
  return optimizers().get(type, cfg.where("type"), cfg.path_of("type")).factory(cfg, std::move(groups));
}

bool gradients_finite(const std::vector<ParamGroup>& groups) {
  for (const auto& g : groups)
    for (const auto& p : g.params) {
      const torch::Tensor& grad = p.grad();
      if (!grad.defined()) continue;
      const torch::Tensor c = grad.contiguous();
      const float* data = c.data_ptr<float>();
      const int64_t n = c.numel();
      std::atomic<bool> finite{true};
      parallel_for(n, 1 << 16, [&](int64_t begin, int64_t end, int) {
        // x * 0 is 0 for a finite x and NaN for NaN or +-Inf, so the sum is NaN exactly when
        // some element is not finite (and the loop vectorizes, unlike a branch per element).
        double s = 0;
        for (int64_t i = begin; i < end; ++i) s += static_cast<double>(data[i]) * 0.0;
        if (!std::isfinite(s)) finite = false;
      });
      if (!finite) return false;
    }
  return true;
}

}  // namespace nrlab::neural
