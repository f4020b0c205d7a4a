// Adaptive density control of 3D Gaussian splatting, the original's schedule (gsplat's
// DefaultStrategy uses the same numbers): the norm of each Gaussian's 2D-mean gradient (in
// normalized device units) is averaged over the views that saw it; every `every` steps from
// `start` to `stop`, Gaussians above `grad_threshold` are cloned when small (max scale <=
// grow_scale x scene scale) and split in two when large (positions drawn from the Gaussian,
// scales / 1.6); then Gaussians with opacity < prune_opacity, and after the first opacity
// reset those larger than prune_scale x scene scale, are removed. Every `reset_every` steps
// opacities are clamped to 2 x prune_opacity (their optimizer moments restart).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <torch/torch.h>

#include "core/config/config.h"
#include "neural/gaussians/gaussian_model.h"
#include "neural/train/method.h"

namespace nrlab::neural {

struct DensifyOptions {
  int64_t start = 500;             ///< first step that densifies
  int64_t stop = 15000;            ///< no densification from this step on
  int64_t every = 100;             ///< steps between densifications
  int64_t reset_every = 3000;      ///< steps between opacity resets (0 = never)
  double grad_threshold = 0.0002;  ///< mean 2D-gradient norm that makes a Gaussian grow
  double grow_scale = 0.01;        ///< clone when max scale <= this x scene scale, else split
  double prune_opacity = 0.005;    ///< remove Gaussians less opaque than this
  double prune_scale = 0.1;        ///< after a reset, remove those larger than this x scene scale
  int64_t max_count = 0;           ///< never grow beyond this many Gaussians (0 = no cap)

  /// From the `densify` map of a gaussians config (keys in configs/README.md).
  static DensifyOptions from_config(const Config& cfg);
  std::string to_string() const;
};

/// What one densification did.
struct DensifyCounts {
  int64_t cloned = 0, split = 0, pruned = 0, before = 0, after = 0;
};

class DensifyStrategy {
 public:
  /// For a model of `n` Gaussians (statistics start at zero).
  DensifyStrategy(DensifyOptions options, double scene_scale, int64_t n)
      : m_options(options), m_scene_scale(scene_scale) {
    ensure_size(n);
  }

  /// Adds one view's statistics: radii [N] int32 (0 = not seen), mean2d_grad [N, 2] the
  /// gradient of the loss with respect to the 2D means in pixels, for an image of
  /// width x height.
  void accumulate(const torch::Tensor& radii, const torch::Tensor& mean2d_grad, int width, int height);

  /// After optimizer step `step`: densifies, prunes or resets as the schedule says; the model's
  /// parameters are resized in place and the changes returned for the trainer.
  /// `generator_seed` seeds the split positions (reproducible runs).
  std::vector<RowChange> step(int64_t step, GaussianModel& model, uint64_t generator_seed);

  /// The last densification's counts.
  const DensifyCounts& last() const { return m_last; }
  const DensifyOptions& options() const { return m_options; }
  /// Accumulated statistics for checkpoints: [N] gradient-norm sums and view counts (always
  /// both: a fresh strategy asks a checkpoint for them).
  std::vector<std::pair<std::string, torch::Tensor>> state() const;
  void load_state(const std::vector<std::pair<std::string, torch::Tensor>>& state, int64_t rows,
                  const std::string& file);

  /// Densification proper, exposed for tests: clone, split and prune with the current
  /// statistics (`prune_large`: also remove Gaussians above prune_scale).
  std::vector<RowChange> grow_and_prune(GaussianModel& model, bool prune_large, uint64_t generator_seed);
  /// The opacity reset, exposed for tests.
  std::vector<RowChange> reset_opacities(GaussianModel& model);

 private:
  void ensure_size(int64_t n);

  DensifyOptions m_options;
  double m_scene_scale = 1;
  torch::Tensor m_grad_sum;  ///< [N] float64
  torch::Tensor m_views;     ///< [N] int64
  DensifyCounts m_last;
};

}  // namespace nrlab::neural
