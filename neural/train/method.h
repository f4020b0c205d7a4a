// Training methods (nerfstudio's Model + DataManager in one, instant-ngp's testbed modes): a
// method owns its data and model, draws a batch and returns its loss, and evaluates itself.
// The one Trainer (trainer.h) runs every method: optimizer, schedule, EMA, NaN guard,
// checkpoints, metrics and budgets are written once for all of them.
#pragma once

#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include <torch/torch.h>

#include "core/base/registry.h"
#include "core/config/config.h"
#include "core/sampling/pcg32.h"
#include "neural/optim/optimizer.h"
#include "neural/train/method_registry.h"

namespace nrlab::neural {

/// Named scalar values (metrics, statistics), in a stable order.
using Scalars = std::vector<std::pair<std::string, double>>;

struct StepOutput {
  torch::Tensor loss;  ///< scalar float32, differentiable with respect to the parameters
  /// Per-step values, averaged over each logging window in metrics.jsonl ("samples_per_ray").
  Scalars stats;
  /// Quantities processed by the step ("rays", "samples"): logged as rates, NAME_per_second
  /// over each logging window, and as totals and overall rates in summary.json.
  Scalars counts;
};

/// A parameter whose rows a method changed (gsplat's strategies: densify, prune). `param` is
/// the parameter itself, already resized in place (Tensor::set_data, e.g. by remap_rows()) so
/// the model, the parameter groups and the optimizer still hold it; `source[i]` is the old row
/// that new row i continues (its optimizer moments and EMA are kept), or -1 for a new row
/// (moments start at zero, the EMA at its value). Old rows no entry names were removed.
struct RowChange {
  torch::Tensor param;
  std::vector<int64_t> source;
};

/// Replaces the rows of `param` (dim 0) in place: new row i is old row source[i], and the
/// k-th entry -1 takes row k of `added` ([n_new, ...], the same trailing shape). Returns the
/// change for Method::change_parameters(). The gradient is dropped (its shape is stale).
RowChange remap_rows(torch::Tensor param, std::vector<int64_t> source,
                     const torch::Tensor& added = {});

struct EvalOutput {
  Scalars metrics;  ///< e.g. {"psnr", 31.2}, {"ssim", 0.93}; higher-is-better unless named
  std::vector<std::pair<std::string, std::string>> files;  ///< (kind, file) written into out_dir
};

class Method {
 public:
  virtual ~Method() = default;
  Method(const Method&) = delete;
  Method& operator=(const Method&) = delete;
  /// One line: the method, its data and model sizes.
  virtual std::string to_string() const = 0;
  /// The module whose parameters and buffers are trained and checkpointed.
  virtual torch::nn::Module& model() = 0;
  /// The parameters split into groups for the optimizer (grid tables marked is_grid).
  virtual std::vector<ParamGroup> parameter_groups() = 0;
  /// Samples (pixels, rays) in one training batch, for rates in logs and benchmarks.
  virtual int64_t batch_size() const = 0;
  /// Draws batch `step` with `rng` (seeded from the run's seed and the step, so a resumed run
  /// draws the same batches) and returns its loss. Called with gradients enabled.
  virtual StepOutput train_step(int64_t step, Pcg32& rng) = 0;
  /// Called after the optimizer has updated the parameters (occupancy grids, statistics).
  virtual void after_step(int64_t /*step*/) {}
  /// Called after after_step(): a method that adds or removes rows of parameters (densifies,
  /// prunes) does it here and returns what changed; the trainer then keeps the optimizer
  /// moments and EMA of kept rows, starts new rows at zero and drops removed ones.
  virtual std::vector<RowChange> change_parameters(int64_t /*step*/) { return {}; }
  /// The parameters whose row count may change (change_parameters()): a checkpoint restores
  /// them, their optimizer state and EMA with the row counts it saved.
  virtual std::vector<torch::Tensor> variable_row_parameters() { return {}; }
  /// Evaluates on held-out data. With a non-empty `out_dir`, also writes images (reconstruction,
  /// error maps) there and lists them. Called under torch::NoGradGuard.
  virtual EvalOutput evaluate(const std::filesystem::path& out_dir) = 0;
  /// State outside the model's parameters and buffers that a checkpoint keeps (NeRF's
  /// occupancy grid), as named tensors; saved as "method.NAME".
  virtual std::vector<std::pair<std::string, torch::Tensor>> checkpoint_state() { return {}; }
  /// Restores checkpoint_state() from the entries the checkpoint has (an older checkpoint may
  /// lack some; the method then rebuilds what it can). `file` names the checkpoint in errors.
  virtual void load_checkpoint_state(const std::vector<std::pair<std::string, torch::Tensor>>& /*state*/,
                                     const std::string& /*file*/) {}
  /// The metric that summarizes accuracy in progress lines ("psnr").
  virtual std::string primary_metric() const { return "psnr"; }

 protected:
  /// Counts the method as built (counter "methods.built": checking a config builds none).
  Method();
};

/// A method's config read and validated: the first of two steps (nerfstudio's config
/// dataclasses and their setup()). Reading loads no data, builds no model, renders nothing,
/// writes nothing and changes no global state, so a sweep checks every run's config first.
class MethodOptions {
 public:
  virtual ~MethodOptions() = default;
  /// The parameter groups the model will have, in order (optimizer.groups.NAME is read
  /// against them before the model exists).
  virtual std::vector<ParamGroupInfo> parameter_groups() const = 0;
  /// The data provider's explicit step, once when a run starts and before build(): data the
  /// config names that does not exist yet is made (a dataset config that is not in the cache is
  /// path-traced). Nothing by default.
  virtual void prepare_data() const {}
  /// Loads the data and builds the model (after torch::manual_seed, for reproducible
  /// initial values).
  virtual std::unique_ptr<Method> build() const = 0;
};

/// The options of the method named by the config's `method` key (reading only).
std::unique_ptr<MethodOptions> read_method(const Config& cfg);

/// The usual split of a model's parameters: the hash-grid tables `grid` (sparse updates, no
/// weight decay; empty when the encoding has no tables) and every other parameter as
/// "network". Methods that use it declare kGridAndNetworkGroups.
std::vector<ParamGroup> grid_and_network_groups(torch::nn::Module& model,
                                                const std::vector<torch::Tensor>& grid);
/// The groups grid_and_network_groups() makes, for MethodOptions::parameter_groups().
inline const std::vector<ParamGroupInfo> kGridAndNetworkGroups = {{"grid", true}, {"network", false}};


/// read_method(), prepare_data() and build(): the method named by the config's `method` key.
std::unique_ptr<Method> create_method(const Config& cfg);


}  // namespace nrlab::neural
