// Running a sweep: the sweep folder, one run as a child process, the local executor, and the
// Slurm executor (slurm_executor.cpp). Every run is an ordinary run directory of its job kind
// (`nrlab render`, `nrlab train`, ...: core/experiment/job_kind.h) under SWEEP/runs/; the
// executors only decide where and when it runs.
//
// Sweep folder:
//   spec.yaml            the resolved spec
//   plan.json            the runs: name, axis values, seed, overrides (plan_to_json)
//   runs/NAME/           the run directories (config.yaml, summary.json, outputs)
//   status/NAME.json     the executor's record of each run (RunRecord)
//   logs/NAME.log        each run's output
//   results.csv, results.jsonl   one row per run (results.h)
//   slurm/               batch scripts, job ids and task logs (Slurm executor)
#pragma once

#include <csignal>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "core/base/json.h"
#include "core/base/registry.h"
#include "core/experiment/sweep_spec.h"

namespace nrlab {

struct SweepOptions {
  std::filesystem::path out;       ///< the sweep folder (empty: runs/sweep/<name>)
  std::string executor = "local";  ///< a registered executor (executors(): local, slurm)
  int jobs = 0;                    ///< local: concurrent runs (0: cores / threads per run)
  std::filesystem::path nrlab;     ///< the nrlab binary the runs use (empty: see nrlab_binary())
  double slurm_poll_seconds = 2.0;  ///< how often the Slurm executor asks squeue
};

/// Checks one run's config without running it (unknown keys, bad values, missing files):
/// the CLI passes the job kind's own check. Throws ConfigError / InputError.
using RunValidator = std::function<void(const std::string& command,
                                        const std::filesystem::path& base,
                                        const std::vector<std::string>& overrides)>;

/// What the executor records about one run (status/NAME.json).
struct RunRecord {
  std::string name;
  std::string status;       ///< "ok", "failed", "timeout", "interrupted"
  int exit_code = 0;        ///< of the run's process (-1 when it was killed by a signal)
  int signal = 0;           ///< the signal that ended it, if any
  std::string error;        ///< the run's error message, or the end of its log
  double wall_seconds = 0;  ///< as measured by the executor
  int64_t peak_rss_bytes = 0;
  int attempts = 1;
  std::string executor;     ///< "local" or "slurm"
  std::string host;
  std::string slurm_job;    ///< "JOBID_TASK" for Slurm tasks

  Json to_json() const;
  static RunRecord from_json(const Json& j);
};

struct SweepOutcome {
  std::filesystem::path dir;
  int total = 0, ok = 0, failed = 0, skipped = 0;  ///< skipped: finished before this call
  bool interrupted = false;
};

/// What an executor is handed: the sweep folder and its plan (plan.json), the spec and the
/// options, and the runs still to do.
struct ExecutionRequest {
  const std::filesystem::path& dir;
  const Json& plan;
  const SweepSpec& spec;
  const SweepOptions& options;
  bool reference_todo = false;  ///< the reference run is not finished
  const std::vector<int>& todo;  ///< plan indices of the unfinished runs
};

/// Where a sweep's runs execute (the family "executor": `local`, `slurm`). Every executor runs
/// each run as `nrlab sweep --task`'s child does, so results can only differ where runs do.
struct Executor {
  /// Fails (InputError) before anything is written when the executor cannot run here.
  std::function<void()> check;
  /// Runs the request's runs, counting into the outcome; on an interrupt stops them cleanly.
  std::function<void(const ExecutionRequest& request, SweepOutcome& outcome)> execute;
};
using ExecutorRegistry = Registry<Executor()>;

/// Every executor, by --executor; filled by the registration step (register_core()).
ExecutorRegistry& executors();
/// Adds `local` and `slurm`.
void register_builtin_executors(ExecutorRegistry& registry);

/// Checks every run of `plan` (the reference first) with `validate`, before anything runs or
/// is written: ConfigError naming the run and its overrides for the first invalid one. The
/// validator builds, renders and writes nothing, so neither does this.
void validate_sweep(const SweepSpec& spec, const SweepPlan& plan, const RunValidator& validate);

/// Runs (or resumes) a sweep: validates every run first, then executes the unfinished ones
/// with the chosen executor and writes results.csv / results.jsonl. A failed run is recorded
/// and does not stop the others. SIGINT / SIGTERM stop the runs in flight cleanly (they are
/// restarted next time) and return with `interrupted` set.
SweepOutcome run_sweep(const SweepSpec& spec, const SweepOptions& options,
                       const RunValidator& validate);

/// Runs one run of the plan in `sweep_dir` (by index, or -1 for the reference) as a child
/// process with `threads` threads and records it; what a Slurm array task does. Returns the
/// record (also written to status/NAME.json).
RunRecord run_sweep_task(const std::filesystem::path& sweep_dir, int index, int threads,
                         const std::string& executor);

/// The sweep folder's plan.json.
Json load_plan(const std::filesystem::path& sweep_dir);
/// Whether runs/NAME holds a finished run (its summary.json says "ok").
bool run_finished(const std::filesystem::path& sweep_dir, const std::string& name);
/// The record of a run, if the executor wrote one.
std::optional<RunRecord> load_run_record(const std::filesystem::path& sweep_dir,
                                         const std::string& name);

/// The nrlab executable for child runs: `configured` if given, else $NRLAB_BINARY, else this
/// process's executable when it is nrlab. InputError when none exists.
std::filesystem::path nrlab_binary(const std::filesystem::path& configured);

/// The sweep folder for `spec` and `options` (options.out or runs/sweep/<name>).
std::filesystem::path sweep_folder(const SweepSpec& spec, const SweepOptions& options);

namespace detail {
/// Set by the sweep's SIGINT/SIGTERM handler (tests may set it to simulate Ctrl-C).
extern volatile std::sig_atomic_t g_sweep_interrupted;

/// The argv of a run (the nrlab binary first): the plan's command and base, the run's
/// overrides, its folder and threads, then the job kind's sweep overrides.
std::vector<std::string> run_argv(const Json& plan, const Json& run,
                                  const std::filesystem::path& sweep_dir, int threads);
}  // namespace detail

}  // namespace nrlab
