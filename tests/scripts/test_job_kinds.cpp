// Job kinds describe themselves and core/experiment reads only the description: every kind the
// application registers is complete and runs as an nrlab command; an unknown `command:` of a
// sweep spec lists every registered kind; a test kind registered here (no nrlab binary knows
// its command, so everything runs in-process) supplies a sweep's defaults, checks every run
// with the sweep overrides applied, and decides results.csv's time and columns and its
// reports' labels, evaluations table and cost figures; the CLI hands the report its figure
// script; a dataset sweep runs end to end through the real binary.
// nrlab-test-labels: integration
#include <cmath>
#include <fstream>

#include "core/base/error.h"
#include "core/base/fs.h"
#include "core/base/json.h"
#include "core/base/strings.h"
#include "core/experiment/job_kind.h"
#include "core/experiment/report.h"
#include "core/experiment/results.h"
#include "core/experiment/sweep_runner.h"
#include "core/experiment/sweep_spec.h"
#include "scripts/cli/cli.h"
#include "scripts/cli/report_tools.h"
#include "tests/scripts/cli_test_util.h"
#include "tests/testing/testing.h"

namespace nrlab {
namespace {

namespace fs = std::filesystem;
using testing::CliResult;
using testing::run_cli;

/// What the test kind's check saw: one entry per call, the run's bench.items and bench.quiet.
std::vector<std::pair<int, bool>>& checked_runs() {
  static std::vector<std::pair<int, bool>> runs;
  return runs;
}

/// A kind no nrlab binary runs, with a value for every field, all unlike the built-in kinds'.
void register_test_kind() {
  if (job_kinds().contains("test_bench")) return;
  job_kinds().add("test_bench", "test: a benchmark-like job", [] {
    JobKind k;
    k.name = "test_bench";
    k.schema = "test_bench";
    k.time_key = "bench.seconds";
    k.time_label = "bench time";
    k.metric = "score";
    k.higher_is_better = true;
    k.seed_key = "bench.seed";
    k.summary_fields = {{"items", "bench.items"}, {"size_mib", "bench.bytes", 1.0 / (1024 * 1024)}};
    k.sweep_overrides = {"bench.quiet=true"};
    k.run_facts = {"bench.tool"};
    k.evaluations_heading = "Bench evaluations";
    k.cost_columns = {"size_mib"};
    k.pareto_columns = {"size_mib"};
    k.check = [](const Config& cfg) {
      Config bench = cfg.child("bench");
      const int items = bench.get<int>("items", 1);
      if (items < 1) bench.fail("items", "must be >= 1");
      bench.get<int64_t>("seed", 0);
      const bool quiet = bench.get<bool>("quiet", false);
      cfg.check_unused();
      checked_runs().emplace_back(items, quiet);
    };
    return k;
  });
}


std::string first_line(const fs::path& p) {
  const std::string text = read_file(p);
  return text.substr(0, text.find('\n'));
}

/// The figure of `name` in a report's figures.json (null when absent).
Json figure_spec(const fs::path& report, const std::string& name) {
  const Json spec = Json::parse_file((report / "figures" / "figures.json").string());
  for (const Json& f : spec.at("figures").as_array())
    if (f.at("name").as_string() == name) return f;
  return Json();
}

/// A test_bench sweep spec over bench.items [1, 2, 3] with two repeats, next to its base.
fs::path bench_spec(const testing::ScratchDir& dir, const std::string& axis_values = "[1, 2, 3]") {
  dir.write("bench.yaml", "bench: {items: 4}\n");
  return dir.write("spec.yaml",
                   "name: bench\ncommand: test_bench\nbase: bench.yaml\n"
                   "axes: [{grid: {bench.items: " +
                       axis_values + "}}]\nrepeats: 2\n");
}

/// A sweep folder of the test kind as its runs would leave it: plan.json from the spec and a
/// finished summary.json (and metrics.jsonl) for every run; run i scores 0.5 + 0.1 i in
/// 0.25 (i + 1) s of bench time and weighs 2 (i + 1) MiB.
fs::path write_bench_sweep(const testing::ScratchDir& dir) {
  const fs::path sweep = dir / "sweep";
  SweepSpec spec = load_sweep_spec(bench_spec(dir));
  const SweepPlan plan = plan_sweep(spec, sweep);
  Json plan_json = plan_to_json(spec, plan);
  plan_json.set("nrlab", "/bin/true");
  write_file_atomic(sweep / "plan.json", plan_json.dump(2) + "\n");
  write_file_atomic(sweep / "spec.yaml", spec.yaml);
  for (const SweepRun& r : plan.runs) {
    const double i = r.index;
    Json bench = Json::object();
    bench.set("seconds", 0.25 * (i + 1));
    bench.set("items", r.index + 1);
    bench.set("bytes", 2.0 * (i + 1) * 1024 * 1024);
    bench.set("tool", "hammer");
    Json metrics = Json::object();
    metrics.set("score", 0.5 + 0.1 * i);
    Json s = Json::object();
    s.set("command", "test_bench");
    s.set("status", "ok");
    s.set("wall_seconds", 1.0 + i);
    s.set("peak_rss_bytes", 64 * 1024 * 1024);
    s.set("bench", bench);
    s.set("metrics", metrics);
    const fs::path run = sweep / "runs" / r.name;
    write_file_atomic(run / "summary.json", s.dump(2) + "\n");
    write_file_atomic(run / "metrics.jsonl",
                      "{\"kind\": \"eval\", \"step\": 1, \"seconds\": 0.1, \"score\": 0.2}\n"
                      "{\"kind\": \"eval\", \"step\": 2, \"seconds\": 0.2, \"score\": 0.4}\n");
  }
  return sweep;
}

TEST(JobKinds, EveryRegisteredKindIsCompleteAndRunsAsAnNrlabCommand) {
  const std::vector<std::string> names = job_kinds().names();
  for (const char* name : {"dataset", "render", "train"})
    EXPECT_NE(std::find(names.begin(), names.end(), name), names.end()) << name;
  for (const std::string& name : names) {
    if (name.rfind("test_", 0) == 0) continue;
    SCOPED_TRACE(name);
    const JobKind k = job_kind(name);
    EXPECT_EQ(k.name, name);
    EXPECT_TRUE(cli::commands().contains(name)) << "a sweep runs `nrlab " << name << "`";
    EXPECT_FALSE(k.schema.empty());
    EXPECT_FALSE(k.time_key.empty());
    EXPECT_FALSE(k.time_label.empty());
    EXPECT_FALSE(k.metric.empty());
    EXPECT_FALSE(k.seed_key.empty());
    EXPECT_TRUE(k.check);
    for (const SummaryField& f : k.summary_fields) {
      EXPECT_FALSE(f.path.empty()) << f.column;
      for (const char* fixed : {"run", "status", "seed", "time_seconds", "wall_seconds",
                                "peak_memory_mib", "attempts", "executor", "error"})
        EXPECT_NE(f.column, fixed) << "a summary field may not replace a fixed column";
    }
  }
  // What the built-in kinds have always been.
  const JobKind render = job_kind("render"), train = job_kind("train");
  EXPECT_EQ(render.time_key, "render.render_seconds");
  EXPECT_EQ(render.metric, "rmse");
  EXPECT_FALSE(render.higher_is_better);
  EXPECT_TRUE(render.sweep_overrides.empty());
  EXPECT_EQ(train.time_key, "train_seconds");
  EXPECT_EQ(train.seed_key, "seed");
  EXPECT_EQ(train.sweep_overrides, std::vector<std::string>{"train.progress=false"});
}

TEST(JobKinds, AnUnknownCommandListsEveryRegisteredKind) {
  register_test_kind();
  testing::ScratchDir dir;
  dir.write("base.yaml", "{}\n");
  try {
    load_sweep_spec(dir.write("spec.yaml", "command: rendr\nbase: base.yaml\n"));
    FAIL() << "expected a ConfigError";
  } catch (const ConfigError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("spec.yaml:1"), std::string::npos) << msg;
    EXPECT_NE(msg.find("did you mean 'render'"), std::string::npos) << msg;
    for (const std::string& name : job_kinds().names())
      EXPECT_NE(msg.find(name), std::string::npos) << name << " missing from: " << msg;
  }
  NR_EXPECT_THROW_MSG(load_sweep_spec(dir.write("spec.yaml", "base: base.yaml\n")), ConfigError,
                      "command");
  // `nrlab info` lists the kinds with the other families.
  CliResult info = run_cli({"info", "--json"});
  ASSERT_EQ(info.code, 0) << info.err;
  const Json j = Json::parse(info.out);
  for (const std::string& name : job_kinds().names())
    EXPECT_TRUE(j.at("job kind").find(name)) << name;
}

TEST(JobKinds, ATestKindSuppliesTheDefaultsAndChecksEveryRun) {
  register_test_kind();
  testing::ScratchDir dir;
  const fs::path spec_file = bench_spec(dir);
  const SweepSpec spec = load_sweep_spec(spec_file);
  EXPECT_EQ(spec.seed_key, "bench.seed");
  EXPECT_EQ(spec.report.metric, "score");
  EXPECT_TRUE(spec.report.higher_is_better);
  const SweepPlan plan = plan_sweep(spec, dir / "sweep");
  ASSERT_EQ(plan.runs.size(), 6u);
  EXPECT_EQ(plan.runs[1].overrides.back().text(), "bench.seed=1");

  // `nrlab sweep --check`: the kind's check on its schema, every run with its overrides and
  // the kind's sweep overrides; nothing is written.
  checked_runs().clear();
  CliResult r =
      run_cli({"sweep", spec_file.string(), "--check", "--out", (dir / "sweep").string()});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("6 runs checked"), std::string::npos) << r.out;
  EXPECT_EQ(checked_runs(), (std::vector<std::pair<int, bool>>{
                                {1, true}, {1, true}, {2, true}, {2, true}, {3, true}, {3, true}}));
  EXPECT_FALSE(fs::exists(dir / "sweep"));
  // A run the kind's check rejects names the run.
  r = run_cli({"sweep", bench_spec(dir, "[1, 0]").string(), "--check"});
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("002_items=0_seed=0"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("must be >= 1"), std::string::npos) << r.err;

  // Each run's command line: the kind's name and, last, its sweep overrides.
  Json plan_json = plan_to_json(spec, plan);
  plan_json.set("nrlab", "/bin/nrlab");
  const std::vector<std::string> argv =
      detail::run_argv(plan_json, plan_json.at("runs").at(0), dir / "sweep", 1);
  EXPECT_EQ(argv[1], "test_bench");
  EXPECT_EQ(argv.back(), "bench.quiet=true");
  plan_json.set("command", "render");
  EXPECT_EQ(detail::run_argv(plan_json, plan_json.at("runs").at(0), dir / "sweep", 1).back(), "1")
      << "render adds nothing after --threads 1";
  plan_json.set("command", "train");
  EXPECT_EQ(detail::run_argv(plan_json, plan_json.at("runs").at(0), dir / "sweep", 1).back(),
            "train.progress=false");
}

TEST(JobKinds, ResultsTakeTheTimeAndColumnsOfTheKind) {
  register_test_kind();
  testing::ScratchDir dir;
  const fs::path sweep = write_bench_sweep(dir);
  std::vector<Json> rows = write_results(sweep);
  ASSERT_EQ(rows.size(), 6u);
  EXPECT_EQ(first_line(sweep / "results.csv"),
            "run,status,bench.items,seed,metric.score,time_seconds,wall_seconds,peak_memory_mib,"
            "items,size_mib");
  for (size_t i = 0; i < rows.size(); ++i) {
    EXPECT_EQ(rows[i].at("status").as_string(), "ok");
    EXPECT_EQ(rows[i].at("time_seconds").as_number(), 0.25 * static_cast<double>(i + 1));
    EXPECT_EQ(rows[i].at("items").as_number(), static_cast<double>(i + 1));
    EXPECT_EQ(rows[i].at("size_mib").as_number(), 2.0 * static_cast<double>(i + 1));
  }
  // The same folder read as another kind: the time and columns follow the description, not
  // the summaries' contents.
  Json plan = Json::parse_file((sweep / "plan.json").string());
  plan.set("command", "render");
  write_file_atomic(sweep / "plan.json", plan.dump(2) + "\n");
  rows = write_results(sweep);
  EXPECT_FALSE(rows[0].find("time_seconds"));
  EXPECT_FALSE(rows[0].find("items"));
  EXPECT_EQ(first_line(sweep / "results.csv"),
            "run,status,bench.items,seed,metric.score,wall_seconds,peak_memory_mib");
}

TEST(JobKinds, ReportsTakeTheLabelsEvaluationsAndCostsOfTheKind) {
  register_test_kind();
  testing::ScratchDir dir;
  const fs::path sweep = write_bench_sweep(dir);
  // No figure script: the figures are skipped with a warning, their specs are still written.
  ReportOptions options;
  options.figures_script = dir / "no_figures.py";
  ReportResult r = write_report(sweep, options);
  ASSERT_FALSE(r.warnings.empty());
  EXPECT_NE(r.warnings[0].find("no_figures.py not found"), std::string::npos) << r.warnings[0];
  const fs::path report = sweep / "report";
  const Json pareto = figure_spec(report, "pareto_time");
  ASSERT_TRUE(pareto.is_object());
  EXPECT_EQ(pareto.at("title").as_string(), "score against bench time");
  EXPECT_EQ(pareto.at("pareto").at("y").as_string(), "max") << "higher is better";
  const Json size = figure_spec(report, "pareto_size_mib");
  ASSERT_TRUE(size.is_object()) << "the kind's Pareto column";
  EXPECT_EQ(size.at("xlabel").as_string(), "size_mib [MiB]");
  EXPECT_TRUE(figure_spec(report, "pareto_model_size").is_null());
  EXPECT_EQ(figure_spec(report, "curves").at("xlabel").as_string(), "bench time [s]");
  const std::string html = read_file(report / "index.html");
  EXPECT_NE(html.find("<code>nrlab test_bench</code>"), std::string::npos);
  EXPECT_NE(html.find("<th>size_mib [MiB]</th><th>runs ok</th>"), std::string::npos)
      << "the kind's cost column in the table of points";
  EXPECT_NE(html.find("figures skipped"), std::string::npos);

  // A single run: the kind's facts, evaluations table and time label.
  const fs::path run = sweep / "runs" / "000_items=1_seed=0";
  r = write_report(run, options);
  const std::string run_html = read_file(run / "report" / "index.html");
  EXPECT_NE(run_html.find("<p><b>tool</b>: hammer</p>"), std::string::npos);
  EXPECT_NE(run_html.find("<h2>Bench evaluations</h2>"), std::string::npos);
  EXPECT_NE(run_html.find("<th>bench time [s]</th>"), std::string::npos);
  EXPECT_EQ(figure_spec(run / "report", "score_vs_time").at("title").as_string(),
            "score against bench time");
  // Without a figure script at all, the report says so.
  r = write_report(run, ReportOptions{});
  ASSERT_FALSE(r.warnings.empty());
  EXPECT_NE(r.warnings[0].find("no figure script"), std::string::npos) << r.warnings[0];
}

TEST(JobKinds, TheCliLocatesTheFigureScript) {
  unsetenv("NRLAB_FIGURES_SCRIPT");
  EXPECT_EQ(cli::report_figures_script(), testing::source_dir() / "scripts/report/figures.py");
  setenv("NRLAB_FIGURES_SCRIPT", "/elsewhere/figures.py", 1);
  EXPECT_EQ(cli::report_figures_script(), "/elsewhere/figures.py");
  unsetenv("NRLAB_FIGURES_SCRIPT");
  setenv("NRLAB_PYTHON", "/opt/python3", 1);
  EXPECT_EQ(cli::report_options().python, "/opt/python3");
  unsetenv("NRLAB_PYTHON");
  EXPECT_EQ(cli::report_python(), fs::exists("/usr/bin/python3") ? "/usr/bin/python3" : "python3");
}

TEST(JobKinds, ADatasetSweepRunsAndReports) {
  testing::ScratchDir dir;
  testing::BinaryScope bin(testing::nrlab_exe());
  const fs::path src = testing::source_dir();
  dir.write("tiny.yaml", "parent: " + (src / "configs/datasets/benchmark_object.yaml").string() +
                             "\nfilm: {resolution: [12, 8]}\nintegrator: {max_depth: 3}\n"
                             "dataset: {splits: {train: 2, val: 1, test: 1}, aovs: []}\n");
  const fs::path spec = dir.write("spec.yaml",
                                  "name: tiny_dataset\ncommand: dataset\nbase: tiny.yaml\n"
                                  "axes: [{grid: {sampler.spp: [1, 64]}}]\n"
                                  "resources: {threads: 1}\n");
  const fs::path out = dir / "sweep";
  CliResult r = run_cli({"sweep", spec.string(), "--out", out.string()});
  ASSERT_EQ(r.code, 0) << r.out << r.err;
  EXPECT_NE(r.out.find("2 runs: 2 ok"), std::string::npos) << r.out;
  EXPECT_EQ(first_line(out / "results.csv"),
            "run,status,sampler.spp,metric.noise_ceiling_psnr_srgb,metric.noise_ceiling_rmse,"
            "time_seconds,wall_seconds,peak_memory_mib,spp,views,attempts,executor");
  std::vector<Json> rows;
  for (const std::string& line : split(read_file(out / "results.jsonl"), '\n'))
    if (!line.empty()) rows.push_back(Json::parse(line));
  ASSERT_EQ(rows.size(), 2u);
  for (const Json& row : rows) {
    EXPECT_GT(row.at("time_seconds").as_number(), 0);
    EXPECT_EQ(row.at("views").as_number(), 4);
  }
  EXPECT_EQ(rows[1].at("spp").as_number(), 64);
  // 64 times the samples: two independent renders of the ground truth agree far better.
  EXPECT_GT(rows[1].at("metric.noise_ceiling_psnr_srgb").as_number(),
            rows[0].at("metric.noise_ceiling_psnr_srgb").as_number() + 6);
  // The report, with figures drawn by the script the CLI found.
  r = run_cli({"report", out.string()});
  ASSERT_EQ(r.code, 0) << r.out << r.err;
  EXPECT_TRUE(fs::exists(out / "report/figures/pareto_time.png")) << r.out;
  const std::string html = read_file(out / "report/index.html");
  EXPECT_NE(html.find("noise_ceiling_psnr_srgb [dB]"), std::string::npos);
  EXPECT_EQ(html.find("figures skipped"), std::string::npos);
}

}  // namespace
}  // namespace nrlab
