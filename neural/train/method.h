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

struct EvalOutput {
  Scalars metrics;  ///< e.g. {"psnr", 31.2}, {"ssim", 0.93}; higher-is-better unless named
  std::vector<std::pair<std::string, std::string>> files;  ///< (kind, file) written into out_dir
};

class Method {
 public:
  virtual ~Method() = default;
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
  /// Called after the optimizer has updated the parameters (occupancy grids, pruning, ...).
  virtual void after_step(int64_t /*step*/) {}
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
};

/// The usual split of a model's parameters: the hash-grid tables `grid` (sparse updates, no
/// weight decay; the group is left out when empty) and every other parameter as "network".
std::vector<ParamGroup> grid_and_network_groups(torch::nn::Module& model,
                                                const std::vector<torch::Tensor>& grid);

/// Factories take the whole train config (schema `train`) and read their own sections (data,
/// model, loss, eval); every value is validated before training starts.
using MethodRegistry = Registry<std::unique_ptr<Method>(const Config& cfg)>;
const MethodRegistry& methods();

/// The method named by the config's `method` key.
std::unique_ptr<Method> create_method(const Config& cfg);

void register_image_fit_method(MethodRegistry& r);
void register_nerf_method(MethodRegistry& r);

}  // namespace nrlab::neural
