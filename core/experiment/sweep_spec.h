// Sweep specs (configs/sweeps/*.yaml, schema "sweep", keys in configs/README.md): a base config
// plus axes, expanded into a plan of ordinary runs.
//
//   command: render                      # the job kind (core/experiment/job_kind.h) of every run
//   base: ../render/cornell_box.yaml     # relative to the spec
//   set: {film.resolution: [128, 128]}   # overrides of every run
//   axes:                                # combined as a cartesian product, in order
//     - grid: {sampler.spp: [1, 4, 16]}  # every combination of the listed values
//     - zip: {a: [1, 2], b: [x, y]}      # the i-th values together (equal lengths)
//     - random: {samples: 8, seed: 1, keys: {optimizer.lr: {log_uniform: [1e-4, 1e-1]}}}
//   repeats: 3                           # each point with seeds seed_start + 0, 1, 2
//   seed_key: sampler.seed
//   reference: {set: {sampler.spp: 4096}, key: metrics.reference, output: image.exr}
//
// Each run of the plan is `nrlab COMMAND BASE key=value ...`; its folder is runs/NAME.
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "core/base/json.h"
#include "core/config/config.h"

namespace nrlab {

/// One key=value assignment; `value` is YAML text ("4", "[128, 128]", "builtin:detail").
struct Assignment {
  std::string key, value;
  std::string text() const { return key + "=" + value; }
};

/// The run every other run is compared against (rendered first, once).
struct SweepReference {
  std::vector<Assignment> set;       ///< overrides on top of the sweep's `set`
  std::string key = "metrics.reference";  ///< the key of each run that receives its output
  std::string output = "image.exr";  ///< the file of the reference run that is passed on
};

/// Resources of one run: threads locally and for Slurm, memory and time limits.
struct SweepResources {
  int threads = 0;                   ///< per run; 0: chosen from the cores and --jobs
  std::string memory = "4G";         ///< Slurm --mem
  int time_minutes = 60;             ///< Slurm --time, and the local executor's limit
  std::string partition;             ///< Slurm partition (empty: the cluster's default)
  int max_parallel = 0;              ///< Slurm array throttle (%N); 0: no limit
  int retries = 1;                   ///< resubmissions of a failed Slurm task
  std::vector<std::string> sbatch_args;  ///< extra sbatch arguments (e.g. --account=x)
};

/// What the report plots: the accuracy metric, which direction is better, the time column.
struct SweepReportSpec {
  std::string metric;                ///< a key of the runs' summary "metrics"
  bool higher_is_better = false;
};

struct SweepSpec {
  std::filesystem::path file;        ///< the spec file (absolute)
  std::string name;
  std::string command;               ///< a registered job kind: `nrlab COMMAND` runs each point
  std::filesystem::path base;        ///< the base config (absolute)
  std::vector<Assignment> set;
  std::optional<SweepReference> reference;
  /// Axis groups in order; each is a list of points, each point a list of assignments.
  std::vector<std::vector<std::vector<Assignment>>> axes;
  std::vector<std::string> axis_keys;  ///< every key the axes vary, in order
  int repeats = 1;
  std::string seed_key;
  int64_t seed_start = 0;
  SweepResources resources;
  SweepReportSpec report;
  std::string yaml;                  ///< the spec as resolved (for the sweep folder and reports)
};

/// Loads and checks a sweep spec. ConfigError (file, line, key) for unknown keys, a command that
/// is no registered job kind, an empty axis, zipped axes of different lengths, a key varied
/// twice, a bad random distribution. The seed key and the report's metric default to the job
/// kind's.
SweepSpec load_sweep_spec(const std::filesystem::path& file,
                          const std::vector<std::string>& overrides = {});

/// One run of a sweep.
struct SweepRun {
  int index = 0;             ///< position in the plan (the Slurm array index)
  std::string name;          ///< folder name under runs/ ("003_spp=16_seed=1")
  std::vector<Assignment> values;  ///< the axis values of this point
  int repeat = 0;
  std::optional<int64_t> seed;     ///< set when repeats > 1
  std::vector<Assignment> overrides;  ///< everything passed: set, reference, axes, seed
  bool is_reference = false;
};

/// The runs of a spec: the reference first (if any, index -1, name "reference"), then every
/// point of the axes' product times the repeats. `sweep_dir` is where the sweep's folder is:
/// each run's reference key names the reference run's output there.
struct SweepPlan {
  std::optional<SweepRun> reference;
  std::vector<SweepRun> runs;
};
SweepPlan plan_sweep(const SweepSpec& spec, const std::filesystem::path& sweep_dir);

/// The plan as JSON (plan.json in the sweep folder) and back; the executors and the report read
/// it, so a sweep folder is self-describing.
Json plan_to_json(const SweepSpec& spec, const SweepPlan& plan);

}  // namespace nrlab
