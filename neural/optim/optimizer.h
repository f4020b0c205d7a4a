// Optimizers (tiny-cuda-nn's optimizers/, PyTorch's param groups): a parameter list split into
// named groups with their own learning rate and L2 regularization, updated in place by fused
// loops over raw memory. Grid tables are updated lazily: a row whose gradient is exactly zero
// this step (no sample touched it) keeps its parameters and moments (instant-ngp's behaviour),
// so a large, sparsely touched hash table does not drift under L2 or momentum.
#pragma once

#include <deque>
#include <memory>
#include <string>
#include <vector>

#include <torch/torch.h>

#include "core/base/parallel.h"
#include "core/base/registry.h"
#include "core/config/config.h"

namespace nrlab::neural {

/// A group of parameters with shared optimizer settings.
struct ParamGroup {
  std::string name;                   ///< "grid", "network", ... (config: optimizer.groups.NAME)
  std::vector<torch::Tensor> params;  ///< float32, contiguous, CPU, requires_grad
  bool is_grid = false;  ///< grid tables: no L2 by default, sparse (row-lazy) updates
};

/// Effective settings of one group after the config is applied.
struct GroupSettings {
  double lr = 1e-2;            ///< base learning rate (the schedule multiplies it)
  double weight_decay = 0;     ///< L2: gradient += weight_decay * parameter
  bool sparse = false;         ///< skip rows whose gradient is exactly zero
};

class Optimizer {
 public:
  virtual ~Optimizer() = default;
  /// Applies one update with every group's learning rate multiplied by `lr_factor` (the
  /// schedule's value for this step). Gradients are read from each parameter's .grad().
  virtual void step(double lr_factor) = 0;
  /// Sets every parameter's gradient to zero (keeps the buffers).
  void zero_grad();
  /// Number of step() calls so far.
  int64_t steps() const { return m_steps; }
  /// Base learning rate of the first group (for logging).
  double base_lr() const { return m_settings.empty() ? 0.0 : m_settings[0].lr; }
  const std::vector<ParamGroup>& groups() const { return m_groups; }
  const std::vector<GroupSettings>& settings() const { return m_settings; }

  /// Optimizer state (moments, step count) as named tensors, for checkpoints.
  virtual std::vector<std::pair<std::string, torch::Tensor>> state() const;
  /// Restores state() output; InputError naming `source` when a tensor is missing or has the
  /// wrong shape (a checkpoint from another config).
  virtual void load_state(const std::vector<std::pair<std::string, torch::Tensor>>& state,
                          const std::string& source);
  virtual std::string to_string() const = 0;

 protected:
  Optimizer(std::vector<ParamGroup> groups, std::vector<GroupSettings> settings);
  /// Per-parameter state tensors (same shape as the parameter), named "NAME.GROUP.INDEX".
  std::vector<std::vector<torch::Tensor>>& add_state(const std::string& name);

  std::vector<ParamGroup> m_groups;
  std::vector<GroupSettings> m_settings;
  int64_t m_steps = 0;
  // A deque: add_state() hands out references that must survive later additions.
  std::deque<std::pair<std::string, std::vector<std::vector<torch::Tensor>>>> m_state;
};

/// Factories take the `optimizer` config map (its `type` already read) and the groups.
using OptimizerRegistry =
    Registry<std::unique_ptr<Optimizer>(const Config& cfg, std::vector<ParamGroup> groups)>;
const OptimizerRegistry& optimizers();

/// Builds the optimizer of `cfg` (keys in configs/README.md, schema `train`, `optimizer.*`).
/// Per-group keys live under optimizer.groups.NAME; a group name the method does not have is a
/// ConfigError.
std::unique_ptr<Optimizer> create_optimizer(const Config& cfg, std::vector<ParamGroup> groups);

/// Reads the settings shared by every optimizer: lr, weight_decay, sparse_grid and the
/// per-group overrides under `groups`.
std::vector<GroupSettings> read_group_settings(const Config& cfg,
                                               const std::vector<ParamGroup>& groups);

void register_adam_optimizer(OptimizerRegistry& r);
void register_sgd_optimizer(OptimizerRegistry& r);

/// Calls update(k_begin, k_end) in parallel over the element ranges of `p`'s rows (the first
/// dimension) that an optimizer must update: every row, or with `sparse` only rows whose
/// gradient `grad` (p's layout) has a non-zero entry. Row-lazy updates are what keep an
/// untouched hash-table row exactly where it is.
template <class Update>
void for_each_updated_range(const torch::Tensor& p, const float* grad, bool sparse,
                            Update&& update) {
  const int64_t row = (sparse && p.dim() >= 2) ? p.numel() / p.size(0) : 1;
  const int64_t n_rows = row > 0 ? p.numel() / row : 0;
  parallel_for(n_rows, std::max<int64_t>(1, (1 << 14) / std::max<int64_t>(row, 1)),
               [&](int64_t begin, int64_t end, int) {
                 if (!sparse) return update(begin * row, end * row);
                 for (int64_t r = begin; r < end; ++r) {
                   bool touched = false;
                   for (int64_t k = r * row; k < (r + 1) * row; ++k) touched |= grad[k] != 0.f;
                   if (touched) update(r * row, (r + 1) * row);
                 }
               });
}

/// True when every gradient of every group is finite (missing gradients count as finite).
bool gradients_finite(const std::vector<ParamGroup>& groups);

}  // namespace nrlab::neural
