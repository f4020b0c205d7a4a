// The one trainer for every method (nerfstudio's Trainer, instant-ngp's testbed loop):
// budgets in steps and seconds, a learning-rate schedule, EMA, a NaN guard, evaluation every N
// steps or seconds, metrics.jsonl, atomic checkpoints (keeping the last K) and exact resume.
//
// Time: `seconds` everywhere is training time, excluding evaluation and checkpoint writing, so
// accuracy-against-time curves compare methods by what training costs. A resumed run continues
// the clock from its checkpoint.
//
// Determinism: the model is initialized after torch::manual_seed(seed), and batch `step` is
// drawn from a PCG32 stream keyed by (seed, step), so with one thread a run stopped at a
// checkpoint and resumed reaches bit-identical parameters.
#pragma once

#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "core/base/json.h"
#include "core/config/config.h"
#include "neural/optim/ema.h"
#include "neural/optim/optimizer.h"
#include "neural/optim/schedule.h"
#include "neural/train/method.h"

namespace nrlab::neural {

struct TrainOptions {
  int64_t max_steps = 1000;         ///< stop after this many steps
  double max_seconds = 0;           ///< stop after this much training time (0 = no limit)
  int64_t log_every = 10;           ///< write a training line to metrics.jsonl every N steps
  int64_t eval_every_steps = 0;     ///< evaluate every N steps (0 = only at the end)
  double eval_every_seconds = 0;    ///< evaluate every S seconds of training (0 = off)
  std::vector<double> eval_at_seconds;  ///< also evaluate when training time reaches each
  int64_t checkpoint_every_steps = 0;  ///< write a checkpoint every N steps (0 = at the end)
  int keep_checkpoints = 3;         ///< keep the newest K checkpoints
  int max_consecutive_nan = 10;     ///< stop after this many skipped steps in a row
  bool progress = true;             ///< progress bar

  /// From the `train` map of a train config.
  static TrainOptions from_config(const Config& cfg);
};

/// Everything the trainer reads from a train config (`train`, `optimizer`, `schedule`, `ema`),
/// read and validated for the parameter groups a method declares; the Trainer is built from it.
struct TrainerOptions {
  TrainOptions train;
  OptimizerBuilder optimizer;
  LrSchedule schedule;
  /// Per group (in the method's order): its own schedule from schedule.groups.NAME, replacing
  /// `schedule` for that group (Gaussian positions decay while colours keep their rate).
  std::vector<std::optional<LrSchedule>> group_schedules;
  double ema_decay = 0;  ///< 0 = no EMA

  /// Reads the sections (nothing is built). ConfigError naming the file, line and key.
  static TrainerOptions read(const Config& cfg, const std::vector<ParamGroupInfo>& groups);
};

/// Where training stands (saved in every checkpoint).
struct TrainState {
  int64_t step = 0;             ///< steps taken (including skipped ones)
  double seconds = 0;           ///< training time so far
  int64_t skipped_steps = 0;    ///< steps skipped for a non-finite loss or gradient
  int64_t consecutive_skips = 0;
  double last_loss = 0;
};

/// Running sums of the methods' per-step stats and counts (StepOutput): the window since the
/// last metrics line, and counts over the whole run.
struct StepTally {
  Scalars stat_sums, count_sums, count_totals;
  int64_t steps = 0;
  double seconds = 0, total_seconds = 0;

  void add(const StepOutput& out, double seconds);
  /// Window averages of the stats and NAME_per_second rates of the counts; resets the window.
  Scalars take_window();
  /// NAME (total) and NAME_per_second (over all training this process ran) for every count.
  Scalars totals() const;
};

/// Thrown when the NaN guard stops training.
class TrainingDiverged : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class Trainer {
 public:
  /// Builds the optimizer, schedule and EMA from `options` for `method`.
  Trainer(const TrainerOptions& options, std::unique_ptr<Method> method, uint64_t seed);
  /// Reads TrainerOptions from `cfg` (the whole train config) for `method`'s groups, then builds.
  Trainer(const Config& cfg, std::unique_ptr<Method> method, uint64_t seed);

  Method& method() { return *m_method; }
  Optimizer& optimizer() { return *m_optimizer; }
  const TrainState& state() const { return m_state; }
  const TrainOptions& options() const { return m_options; }
  TrainOptions& options() { return m_options; }
  const LrSchedule& schedule() const { return m_schedule; }
  /// The learning-rate factor of every group for `step` (its schedule times its lr_scale).
  std::vector<double> lr_factors(int64_t step) const;
  /// Counts of this process's training (rays, samples), with overall rates.
  Scalars throughput() const { return m_tally.totals(); }

  /// One step: loss, NaN guard, backward, optimizer, EMA. Returns false when the step was
  /// skipped; throws TrainingDiverged after max_consecutive_nan skips in a row.
  bool step();
  /// Trains until a budget is exhausted, appending to `run_dir`/metrics.jsonl and writing
  /// checkpoints to `run_dir`/checkpoints; evaluates at the end with outputs in `run_dir`.
  EvalOutput train(const std::filesystem::path& run_dir);
  /// Evaluates (with EMA parameters when enabled); writes images when out_dir is non-empty.
  EvalOutput evaluate(const std::filesystem::path& out_dir);

  /// Writes model, optimizer, EMA and state atomically.
  void save_checkpoint(const std::filesystem::path& file) const;
  /// Restores a checkpoint; with `model_only`, just the model and EMA (for evaluation).
  /// InputError naming the file when it is corrupt or belongs to another model.
  void load_checkpoint(const std::filesystem::path& file, bool model_only = false);

  /// The newest checkpoint in `run_dir`/checkpoints, or an empty path.
  static std::filesystem::path latest_checkpoint(const std::filesystem::path& run_dir);

 private:
  void build(const TrainerOptions& options);
  void write_metrics_line(const Json& line);
  void prune_checkpoints(const std::filesystem::path& dir) const;

  std::unique_ptr<Method> m_method;
  std::vector<ParamGroup> m_groups;
  std::unique_ptr<Optimizer> m_optimizer;
  LrSchedule m_schedule;
  std::vector<std::optional<LrSchedule>> m_group_schedules;
  std::unique_ptr<Ema> m_ema;
  TrainOptions m_options;
  TrainState m_state;
  StepTally m_tally;
  StepOutput m_last_output;
  uint64_t m_seed;
  std::filesystem::path m_metrics_path;
};

}  // namespace nrlab::neural
