// `nrlab train` and `nrlab eval` as library functions, so tests run them in-process.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "core/base/json.h"
#include "core/config/config.h"
#include "core/experiment/job_kind.h"

namespace nrlab::neural {

struct TrainJobResult {
  std::filesystem::path run_dir;
  Json summary;
};

/// Trains the method of `cfg` (schema `train`). Every key is read and validated before the run
/// folder is created. Writes config.yaml, metrics.jsonl, checkpoints/, the method's evaluation
/// outputs and summary.json (status "failed" with the error when training diverges or fails).
TrainJobResult run_train_job(const Config& cfg, const std::filesystem::path& out,
                             const std::string& name);

/// Reads and validates a train config as run_train_job() does (unknown keys, values, the data
/// source, the model's config) without building a model, loading or rendering data, writing
/// anything or changing global state (thread counts, seeds). Throws ConfigError / InputError.
void check_train_config(const Config& cfg);

/// Adds the job kind "train" (what sweeps and reports read about this job: schema, training
/// time, PSNR, the run's seed, steps and model size, no progress bar in sweep logs, the
/// evaluations table, check_train_config()).
void register_train_job_kind(JobKindRegistry& registry);

/// Continues the run in `run_dir` from its newest checkpoint, with its config.yaml plus
/// `overrides` (e.g. train.max_steps=2000). metrics.jsonl keeps the lines up to the checkpoint.
TrainJobResult resume_train_job(const std::filesystem::path& run_dir,
                                const std::vector<std::string>& overrides);

/// Re-evaluates a run: loads `checkpoint` (default: the newest) and writes the method's
/// evaluation outputs, eval.json and the config used (the run's config.yaml with `overrides`,
/// e.g. eval.max_views=0) into `out` (default: RUN_DIR/eval).
TrainJobResult run_eval_job(const std::filesystem::path& run_dir,
                            const std::filesystem::path& checkpoint,
                            const std::filesystem::path& out,
                            const std::vector<std::string>& overrides = {});

}  // namespace nrlab::neural
