#include "neural/optim/optimizer.h"

#include <atomic>
#include <cmath>
#include <cstdint>
#include <cstring>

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
  // Gradients are dropped, not zeroed (PyTorch's set_to_none): the next backward pass then
  // hands its gradient tensors over instead of adding them to zeros. For an 11M-entry hash
  // table that saves a pass that writes the table's size and one that reads it twice.
  for (auto& g : m_groups)
    for (auto& p : g.params) p.mutable_grad() = torch::Tensor();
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
        const torch::Tensor& p = m_groups[g].params[i];
        if (t.sizes() != p.sizes())
          throw InputError(source, format("optimizer state '{}' has shape {}, expected {}", key,
                                          t.sizes(), p.sizes()));
        torch::NoGradGuard no_grad;
        if (per_group[g][i].sizes() != p.sizes()) per_group[g][i] = torch::zeros_like(p);
        per_group[g][i].copy_(t);
      }
}

void copy_kept_rows(torch::Tensor& dst, const torch::Tensor& old, const std::vector<int64_t>& source) {
  std::vector<int64_t> at, from;
  for (size_t i = 0; i < source.size(); ++i)
    if (source[i] >= 0) {
      at.push_back(static_cast<int64_t>(i));
      from.push_back(source[i]);
    }
  torch::NoGradGuard no_grad;
  if (!at.empty())
    dst.index_copy_(0, torch::tensor(at, torch::kInt64),
                    old.index_select(0, torch::tensor(from, torch::kInt64)));
}

void Optimizer::remap_rows(const torch::Tensor& param, const std::vector<int64_t>& source) {
  NR_CHECK_MSG(param.dim() >= 1 && param.size(0) == static_cast<int64_t>(source.size()),
               "remap_rows: the parameter has {} rows but the change {}",
               param.dim() >= 1 ? param.size(0) : 0, source.size());
  torch::NoGradGuard no_grad;
  bool found = false;
  for (size_t g = 0; g < m_groups.size(); ++g)
    for (size_t i = 0; i < m_groups[g].params.size(); ++i) {
      if (!m_groups[g].params[i].is_same(param)) continue;
      found = true;
      for (auto& [name, per_group] : m_state) {
        torch::Tensor fresh = torch::zeros_like(param);
        copy_kept_rows(fresh, per_group[g][i], source);
        per_group[g][i] = fresh;
      }
    }
  NR_CHECK_MSG(found, "remap_rows: the parameter is in none of the optimizer's groups");
}

void check_group_keys(const Config& per_group, const std::vector<ParamGroupInfo>& groups) {
  std::vector<std::string> names;
  for (const auto& g : groups) names.push_back(g.name);
  for (const auto& key : per_group.keys())
    if (std::find(names.begin(), names.end(), key) == names.end())
      per_group.fail(key, format("this method has no parameter group '{}'{}; its groups: {}", key,
                                 did_you_mean(key, names), join(names, ", ")));
}

std::vector<GroupSettings> read_group_settings(const Config& cfg,
                                               const std::vector<ParamGroupInfo>& groups) {
  const double lr = cfg.get<double>("lr", 1e-2);
  if (!(lr > 0)) cfg.fail("lr", format("the learning rate must be > 0, got {}", lr));
  const double weight_decay = cfg.get<double>("weight_decay", 0.0);
  if (!(weight_decay >= 0)) cfg.fail("weight_decay", "must be >= 0");
  const bool sparse_grid = cfg.get<bool>("sparse_grid", true);
  Config per_group = cfg.child("groups");
  check_group_keys(per_group, groups);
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

OptimizerRegistry& optimizers() {
  static OptimizerRegistry registry("optimizer");
  return registry;
}

std::vector<ParamGroupInfo> group_infos(const std::vector<ParamGroup>& groups) {
  std::vector<ParamGroupInfo> out;
  for (const auto& g : groups) out.push_back({g.name, g.is_grid});
  return out;
}

OptimizerBuilder read_optimizer(const Config& cfg, const std::vector<ParamGroupInfo>& groups) {
  const std::string type = cfg.get<std::string>("type", "adam");
  OptimizerBuilder build =
      optimizers().get(type, cfg.where("type"), cfg.path_of("type")).factory(cfg, groups);
  // The model's groups must be the ones the config was read for (the settings are per group).
  return [build, groups](std::vector<ParamGroup> params) {
    NR_CHECK(params.size(), ==, groups.size());
    for (size_t i = 0; i < groups.size(); ++i)
      NR_CHECK_MSG(params[i].name == groups[i].name && params[i].is_grid == groups[i].is_grid,
                   "the optimizer was read for group '{}' but is built for '{}'", groups[i].name,
                   params[i].name);
    return build(std::move(params));
  };
}

std::unique_ptr<Optimizer> create_optimizer(const Config& cfg, std::vector<ParamGroup> groups) {
  return read_optimizer(cfg, group_infos(groups))(std::move(groups));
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
        // An element is NaN or +-Inf exactly when its exponent bits are all set. An OR of
        // integer flags vectorizes (a floating-point sum would not: its order is fixed), so
        // this reads the gradient at memory speed: 44 MB of hash table in about 1 ms.
        uint32_t bad = 0;
        for (int64_t i = begin; i < end; ++i) {
          uint32_t bits;
          std::memcpy(&bits, data + i, sizeof bits);
          bad |= static_cast<uint32_t>((bits & 0x7f800000u) == 0x7f800000u);
        }
        if (bad) finite = false;
      });
      if (!finite) return false;
    }
  return true;
}

}  // namespace nrlab::neural
