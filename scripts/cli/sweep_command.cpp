// nrlab sweep SPEC [--executor local|slurm] [--jobs N]: runs an ablation sweep.
// nrlab sweep --task I SWEEP_DIR: one run of a sweep (what each Slurm array task executes).
// nrlab report DIR: the HTML report of a run or a sweep.
#include <charconv>
#include <cstdio>

#include "core/base/error.h"
#include "core/base/format.h"
#include "core/base/parallel.h"
#include "core/base/strings.h"
#include "core/config/config.h"
#include "core/experiment/job_kind.h"
#include "core/experiment/report.h"
#include "core/experiment/sweep_runner.h"
#include "scripts/cli/cli.h"
#include "scripts/cli/report_tools.h"

namespace nrlab::cli {

namespace {

int parse_int_option(const std::string& name, const std::string& value, int min) {
  int n = 0;
  auto [ptr, ec] = std::from_chars(value.data(), value.data() + value.size(), n);
  if (ec != std::errc() || ptr != value.data() + value.size() || n < min)
    throw ConfigError({"command line"}, "",
                      format("--{} expects an integer >= {}, got '{}'", name, min, value));
  return n;
}

/// The job kind's own check, for every run of a sweep before it starts: the run's config as
/// the run will read it (the sweep's overrides, then the kind's own sweep overrides).
void validate_run(const std::string& command, const std::filesystem::path& base,
                  const std::vector<std::string>& overrides) {
  const JobKind kind = job_kind(command);
  Config cfg = Config::load(base, kind.schema);
  cfg.apply_overrides(overrides);
  cfg.apply_overrides(kind.sweep_overrides);
  kind.check(cfg);
}

int run_task(const Args& args, const std::string& task) {
  args.check_options_used();
  if (args.positionals.size() != 1 || !args.overrides.empty())
    throw ConfigError({"command line"}, "", "usage: nrlab sweep --task INDEX|reference SWEEP_DIR");
  const int index = task == "reference" ? -1 : parse_int_option("task", task, 0);
  const int threads = args.threads.value_or(1) == 0 ? hardware_threads() : args.threads.value_or(1);
  RunRecord r = run_sweep_task(args.positionals[0], index, threads, "slurm");
  std::printf("%s: %s%s\n", r.name.c_str(), r.status.c_str(),
              r.error.empty() ? "" : (": " + r.error).c_str());
  return r.status == "ok" ? 0 : 1;
}

int run_sweep_command(const Args& args) {
  if (auto task = args.option("task")) return run_task(args, *task);
  const bool check_only = args.flag("check");
  SweepOptions o;
  o.executor = args.option("executor").value_or("local");
  if (auto jobs = args.option("jobs")) o.jobs = parse_int_option("jobs", *jobs, 1);
  if (auto bin = args.option("nrlab")) o.nrlab = *bin;
  if (auto poll = args.option("poll-seconds")) o.slurm_poll_seconds = std::stod(*poll);
  args.check_options_used();
  if (args.positionals.size() != 1)
    throw ConfigError({"command line"}, "",
                      "usage: nrlab sweep SPEC [key=value ...] [--executor local|slurm] [--jobs N]"
                      " [--out DIR] (see nrlab sweep --help)");
  o.out = args.out;
  SweepSpec spec = load_sweep_spec(args.positionals[0], args.overrides);
  if (args.threads) spec.resources.threads = *args.threads;
  if (check_only) {
    // Every run's config, checked as the runs would check it; nothing is written.
    const SweepPlan plan = plan_sweep(spec, sweep_folder(spec, o));
    validate_sweep(spec, plan, validate_run);
    std::printf("sweep %s: %zu runs%s checked: every config is valid\n", spec.name.c_str(),
                plan.runs.size(), plan.reference ? " and the reference" : "");
    return 0;
  }
  SweepOutcome r = run_sweep(spec, o, validate_run);
  std::printf("sweep %s: %d runs: %d ok, %d failed, %d finished before%s\n", spec.name.c_str(),
              r.total, r.ok, r.failed, r.skipped, r.interrupted ? " (interrupted)" : "");
  std::printf("  folder   %s\n  results  %s\n", r.dir.string().c_str(),
              (r.dir / "results.csv").string().c_str());
  if (r.interrupted) {
    std::printf("  interrupted: run the same command again to resume\n");
    return 130;
  }
  return r.failed > 0 ? 1 : 0;
}

int run_report_command(const Args& args) {
  args.check_options_used();
  if (args.positionals.size() != 1 || !args.overrides.empty())
    throw ConfigError({"command line"}, "", "usage: nrlab report DIR [--out REPORT_DIR]");
  const ReportOptions options = report_options();
  ReportResult r = write_report(args.positionals[0], options, args.out);
  std::printf("report   %s\n", r.index.string().c_str());
  for (const auto& w : r.warnings) std::printf("  warning: %s\n", w.c_str());
  for (const auto& w : r.warnings)
    if (w.rfind("figures skipped", 0) == 0) {
      std::printf("  (set NRLAB_FIGURES_SCRIPT to scripts/report/figures.py to draw them)\n");
      break;
    }
  return 0;
}

}  // namespace

void register_sweep_command(CommandRegistry& r) {
  r.add("sweep", "run an ablation sweep", [] {
    Command c;
    c.summary = "run an ablation sweep locally or on Slurm (configs/sweeps/)";
    c.usage =
        "Usage: nrlab sweep SPEC [key=value ...] [--executor local|slurm] [--jobs N] [--out DIR]\n"
        "       nrlab sweep --task INDEX|reference [--threads N] SWEEP_DIR\n\n"
        "Runs every point of the sweep SPEC (configs/sweeps/*.yaml; keys in configs/README.md,\n"
        "\"Sweep specs\") as an ordinary run folder under DIR/runs/ (default DIR:\n"
        "runs/sweep/<name>) of the spec's job kind (`command`: " +
        join(job_kinds().names(), ", ") +
        ").\nEvery run's config is checked before anything runs. Running the\n"
        "same command again resumes: finished runs are skipped, unfinished ones restarted.\n"
        "  --executor local  up to --jobs runs at a time (default: cores / threads per run),\n"
        "                    threads per run from resources.threads or cores / jobs\n"
        "  --executor slurm  one job-array task per run via sbatch (resources.*, slurm.*),\n"
        "                    followed with squeue / sacct -c; failed tasks are resubmitted\n"
        "                    when the cluster caused them (slurm.retries)\n"
        "  key=value         overrides of the spec itself (e.g. repeats=1)\n"
        "Writes DIR/results.csv and DIR/results.jsonl (axis values, metrics, time, memory,\n"
        "status). Ctrl-C stops the runs in flight; the sweep resumes where it stopped.\n"
        "  --check           only check every run's config (nothing runs or is written)\n"
        "--task runs one run of an existing sweep folder (what each Slurm task executes).\n"
        "Then: nrlab report DIR.\n\nExecutors (--executor):\n" +
        registry_listing(executors());
    c.value_options = {"executor", "jobs", "task", "nrlab", "poll-seconds"};
    c.run = run_sweep_command;
    return c;
  });
  r.add("report", "write a run's or a sweep's HTML report", [] {
    Command c;
    c.summary = "write the HTML report of a run or a sweep (figures, tables, images)";
    c.usage =
        "Usage: nrlab report DIR [--out REPORT_DIR]\n\n"
        "Writes a static HTML page (no network needed) into REPORT_DIR (default DIR/report):\n"
        "index.html with the config and provenance, metric-against-time curves from\n"
        "metrics.jsonl, for a sweep the Pareto front of accuracy against time and tables\n"
        "sorted by the metric (mean +- standard deviation over repeats), and reference |\n"
        "result | error map with zoomed crops for image outputs. Figures (matplotlib, via\n"
        "scripts/report/figures.py) are also saved as PNG, PDF and SVG for papers.\n"
        "  NRLAB_FIGURES_SCRIPT  the figure script (default: the source tree's)\n"
        "  NRLAB_PYTHON          its interpreter (default: /usr/bin/python3)\n";
    c.run = run_report_command;
    return c;
  });
}

}  // namespace nrlab::cli
