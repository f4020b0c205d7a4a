// Optimizers (tiny-cuda-nn's optimizers/, PyTorch's param groups): a parameter list split into
// named groups with their own learning rate and L2 regularization, updated in place by fused
// loops over raw memory. Grid tables are updated lazily: a row whose gradient is exactly zero
// this step (no sample touched it) keeps its parameters and moments (instant-ngp's behaviour),
// so a large, sparsely touched hash table does not drift under L2 or momentum.
#pragma once

#include <deque>
#include <functional>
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
  /// Multiplies the group's configured learning rate: a method's unit for it (Gaussian
  /// positions: the scene's extent, the original 3DGS's spatial_lr_scale).
  double lr_scale = 1;
};

/// What an optimizer config is read against before any parameter exists: a group's name and
/// kind (a method declares the groups its model will have).
struct ParamGroupInfo {
  std::string name;
  bool is_grid = false;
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
  /// Applies one update with group g's learning rate multiplied by factors[g] (the schedule's
  /// value for this step). Gradients are read from each parameter's .grad().
  virtual void step(const std::vector<double>& factors) = 0;
  /// step() with one factor for every group.
  void step(double lr_factor) { step(std::vector<double>(m_groups.size(), lr_factor)); }
  /// Drops every parameter's gradient (undefined, as PyTorch's set_to_none): the next
  /// backward pass hands its gradient tensors over instead of adding them to zeros.
  void zero_grad();
  /// Number of step() calls so far.
  int64_t steps() const { return m_steps; }
  /// Base learning rate of the first group (for logging).
  double base_lr() const { return m_settings.empty() ? 0.0 : m_settings[0].lr; }
  const std::vector<ParamGroup>& groups() const { return m_groups; }
  const std::vector<GroupSettings>& settings() const { return m_settings; }

  /// Optimizer state (moments, step count) as named tensors, for checkpoints.
  virtual std::vector<std::pair<std::string, torch::Tensor>> state() const;
  /// Restores state() output; InputError naming `source` when a tensor is missing or its
  /// shape is not its parameter's (a checkpoint from another config). A parameter resized
  /// since the optimizer was built (changed rows) takes state of its new shape.
  virtual void load_state(const std::vector<std::pair<std::string, torch::Tensor>>& state,
                          const std::string& source);
  /// Follows a parameter whose rows changed (it is resized already): every per-parameter state
  /// keeps the rows of kept ones (`source[i]` >= 0: old row), zero for new ones (-1).
  void remap_rows(const torch::Tensor& param, const std::vector<int64_t>& source);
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

/// An optimizer config read and validated for a method's declared groups, not yet built:
/// calling it with the model's parameter groups (the same names, in the same order) builds the
/// optimizer and its state.
using OptimizerBuilder = std::function<std::unique_ptr<Optimizer>(std::vector<ParamGroup> groups)>;

/// Factories read the `optimizer` config map (its `type` already read) for the groups.
using OptimizerRegistry =
    Registry<OptimizerBuilder(const Config& cfg, const std::vector<ParamGroupInfo>& groups)>;
/// Every optimizer, by `optimizer.type`; filled by the registration step (register_neural()).
OptimizerRegistry& optimizers();

/// Reads the optimizer of `cfg` (keys in configs/README.md, schema `train`, `optimizer.*`) for
/// `groups`. Per-group keys live under optimizer.groups.NAME; a group name the method does not
/// have is a ConfigError.
OptimizerBuilder read_optimizer(const Config& cfg, const std::vector<ParamGroupInfo>& groups);
/// read_optimizer() for the groups' names and kinds, then builds it for them.
std::unique_ptr<Optimizer> create_optimizer(const Config& cfg, std::vector<ParamGroup> groups);

/// The names and kinds of `groups`.
std::vector<ParamGroupInfo> group_infos(const std::vector<ParamGroup>& groups);

/// ConfigError for a key of `per_group` (a `groups` map) that names none of `groups`.
void check_group_keys(const Config& per_group, const std::vector<ParamGroupInfo>& groups);

/// Reads the settings shared by every optimizer: lr, weight_decay, sparse_grid and the
/// per-group overrides under `groups`.
std::vector<GroupSettings> read_group_settings(const Config& cfg,
                                               const std::vector<ParamGroupInfo>& groups);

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

/// Copies the rows of `old` that `source` keeps into `dst`: dst[i] = old[source[i]] for every
/// source[i] >= 0 (other rows of `dst` are left as they are). For state that follows changed
/// rows (optimizer moments, EMA shadows).
void copy_kept_rows(torch::Tensor& dst, const torch::Tensor& old, const std::vector<int64_t>& source);

/// True when every gradient of every group is finite (missing gradients count as finite).
bool gradients_finite(const std::vector<ParamGroup>& groups);

}  // namespace nrlab::neural
