// nrlab sweep with the local executor end to end (child nrlab processes): a small path-tracer
// spp sweep with a reference, resumed (finished runs skipped, a partial one restarted), a
// failing run recorded without stopping the others, Ctrl-C stopping cleanly and resuming, an
// image_fit sweep, and nrlab report on both checked in headless Chromium (no console errors,
// every image loaded, a screenshot).
// nrlab-test-labels: integration
#include <atomic>
#include <chrono>
#include <csignal>
#include <fstream>
#include <sstream>
#include <thread>

#include "core/base/json.h"
#include "core/base/log.h"
#include "core/experiment/results.h"
#include "scripts/cli/cli.h"
#include "tests/scripts/cli_test_util.h"
#include "tests/testing/testing.h"

namespace nrlab {
namespace {

namespace fs = std::filesystem;

using testing::BinaryScope;
using testing::CliResult;
using testing::nrlab_exe;

CliResult run(std::vector<std::string> args) {
  return testing::run_cli(std::move(args));
}

/// A wrapper around nrlab: `prelude` (shell) runs first, then nrlab with the same arguments.
fs::path wrapper(const testing::ScratchDir& dir, const std::string& name, const std::string& prelude) {
  fs::path p = dir.write(name, "#!/bin/sh\n" + prelude + "\nexec '" + nrlab_exe().string() + "' \"$@\"\n");
  fs::permissions(p, fs::perms::owner_all);
  return p;
}

/// A small Cornell-box spp sweep: 16x16, spp 1 and 16, two seeds, a 256-spp reference.
fs::path pt_spec(const testing::ScratchDir& dir) {
  return testing::small_pt_sweep(dir, "pt_test");
}

std::vector<Json> results_of(const fs::path& sweep) {
  std::vector<Json> rows;
  std::ifstream in(sweep / "results.jsonl");
  for (std::string line; std::getline(in, line);) rows.push_back(Json::parse(line));
  return rows;
}

std::string read(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

/// Runs scripts/report/browser-check.sh on a report; the screenshot stays in the scratch folder.
void expect_browser_ok(const fs::path& index, const fs::path& screenshot) {
  auto [code, out] = testing::shell((testing::source_dir() / "scripts/report/browser-check.sh").string() +
                                    " '" + index.string() + "' '" + screenshot.string() + "'");
  EXPECT_EQ(code, 0) << out;
  EXPECT_NE(out.find("browser-check: ok"), std::string::npos) << out;
  EXPECT_GT(fs::file_size(screenshot), 10000u);
}

TEST(Sweep, LocalSweepRunsResumesAndReports) {
  testing::ScratchDir dir;
  BinaryScope bin(nrlab_exe());
  const fs::path spec = pt_spec(dir), out = dir / "sweep";
  CliResult r = run({"sweep", spec.string(), "--out", out.string(), "--jobs", "2"});
  ASSERT_EQ(r.code, 0) << r.out << r.err;
  EXPECT_NE(r.out.find("4 runs: 4 ok, 0 failed, 0 finished before"), std::string::npos) << r.out;

  // Every run is an ordinary run folder; the reference came first and fed every run.
  for (const char* f : {"plan.json", "spec.yaml", "results.csv", "results.jsonl",
                        "runs/reference/image.exr", "runs/000_spp=1_seed=0/summary.json",
                        "runs/003_spp=16_seed=1/config.yaml", "logs/000_spp=1_seed=0.log",
                        "status/003_spp=16_seed=1.json"})
    EXPECT_TRUE(fs::exists(out / f)) << f;
  std::vector<Json> rows = results_of(out);
  ASSERT_EQ(rows.size(), 4u);
  double rmse1 = 0, rmse16 = 0;
  for (const Json& row : rows) {
    EXPECT_EQ(row.at("status").as_string(), "ok") << row.dump();
    EXPECT_GT(row.at("time_seconds").as_number(), 0);
    EXPECT_GT(row.at("peak_memory_mib").as_number(), 1);
    (row.at("sampler.spp").as_string() == "1" ? rmse1 : rmse16) += row.at("metric.rmse").as_number();
  }
  // 16x the samples: RMSE about 4x lower (the reference's own noise is small at 256 spp).
  EXPECT_GT(rmse1 / rmse16, 2.5) << rmse1 << " " << rmse16;
  const std::string csv = read(out / "results.csv");
  EXPECT_EQ(csv.substr(0, csv.find('\n')),
            "run,status,sampler.spp,seed,metric.mse,metric.rmse,metric.relmse,metric.psnr_srgb,"
            "metric.ssim_srgb,time_seconds,wall_seconds,peak_memory_mib,spp,attempts,executor");
  // Each render logged its convergence against the reference, pass by pass (1, 3, 7, 15, 16
  // spp); the last line is the final error.
  {
    std::ifstream in(out / "runs/003_spp=16_seed=1/metrics.jsonl");
    std::vector<Json> lines;
    for (std::string line; std::getline(in, line);) lines.push_back(Json::parse(line));
    ASSERT_EQ(lines.size(), 5u);
    EXPECT_EQ(lines.back().at("spp").as_number(), 16);
    EXPECT_EQ(lines.back().at("rmse").as_number(), rows[3].at("metric.rmse").as_number());
    EXPECT_GT(lines.front().at("rmse").as_number(), lines.back().at("rmse").as_number());
  }
  // The same seed renders the same image in any run: the two repeats differ, reruns would not.
  EXPECT_NE(rows[0].at("metric.rmse").as_number(), rows[1].at("metric.rmse").as_number());

  // Resume: nothing to do.
  const auto stamp = fs::last_write_time(out / "status/000_spp=1_seed=0.json");
  r = run({"sweep", spec.string(), "--out", out.string()});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("0 ok, 0 failed, 4 finished before"), std::string::npos) << r.out;
  EXPECT_EQ(fs::last_write_time(out / "status/000_spp=1_seed=0.json"), stamp);
  // A partial run (no summary) is restarted, the rest skipped; it renders the same numbers.
  const double before = rows[2].at("metric.rmse").as_number();
  fs::remove(out / "runs/002_spp=16_seed=0/summary.json");
  r = run({"sweep", spec.string(), "--out", out.string()});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("1 ok, 0 failed, 3 finished before"), std::string::npos) << r.out;
  rows = results_of(out);
  EXPECT_EQ(rows[2].at("attempts").as_number(), 2);
  EXPECT_EQ(rows[2].at("metric.rmse").as_number(), before) << "renders are deterministic";
  // A changed spec does not silently mix into the folder.
  r = run({"sweep", spec.string(), "repeats=3", "--out", out.string()});
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("different sweep"), std::string::npos) << r.err;

  // The report: figures, tables with units, images; checked in a browser.
  r = run({"report", out.string()});
  ASSERT_EQ(r.code, 0) << r.out << r.err;
  const fs::path index = out / "report/index.html";
  for (const char* f : {"figures/pareto_time.png", "figures/pareto_time.pdf",
                        "figures/pareto_time.svg", "figures/metric_vs_spp.png", "figures/curves.png",
                        "images/p000_reference.png", "images/p000_error.png",
                        "images/p000_crop0_result.png"})
    EXPECT_TRUE(fs::exists(out / "report" / f)) << f;
  const std::string html = read(index);
  EXPECT_NE(html.find("RMSE [linear radiance]"), std::string::npos);
  EXPECT_NE(html.find("&plusmn;"), std::string::npos) << "repeats give mean +- sd";
  EXPECT_NE(html.find("time [s]"), std::string::npos);
  EXPECT_EQ(html.find("http://"), std::string::npos) << "the page needs no network";
  EXPECT_EQ(html.find("https://"), std::string::npos);
  expect_browser_ok(index, dir / "pt_report.png");
}

TEST(Sweep, AFailedRunIsRecordedAndTheOthersFinish) {
  testing::ScratchDir dir;
  // Runs with 16 spp fail as a crashing program would; the others run normally.
  fs::path flaky = wrapper(dir, "flaky.sh",
                           "case \"$*\" in *sampler.spp=16*) echo 'simulated crash' >&2; exit 3;; esac");
  BinaryScope bin(flaky);
  const fs::path out = dir / "sweep";
  CliResult r = run({"sweep", pt_spec(dir).string(), "--out", out.string(), "--jobs", "2"});
  EXPECT_EQ(r.code, 1) << r.out << r.err;
  EXPECT_NE(r.out.find("4 runs: 2 ok, 2 failed"), std::string::npos) << r.out;
  std::vector<Json> rows = results_of(out);
  ASSERT_EQ(rows.size(), 4u);
  EXPECT_EQ(rows[0].at("status").as_string(), "ok");
  EXPECT_EQ(rows[2].at("status").as_string(), "failed");
  EXPECT_NE(rows[2].at("error").as_string().find("simulated crash"), std::string::npos)
      << rows[2].dump();
  EXPECT_FALSE(rows[2].find("metric.rmse"));
  // The report shows failed runs too.
  r = run({"report", out.string()});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(read(out / "report/index.html").find("simulated crash"), std::string::npos);
}

TEST(Sweep, InterruptStopsCleanlyAndTheSweepResumes) {
  testing::ScratchDir dir;
  fs::path slow = wrapper(dir, "slow.sh", "sleep 3");
  const fs::path spec = pt_spec(dir), out = dir / "sweep";
  {
    BinaryScope bin(slow);
    // Ctrl-C once the first run after the reference is under way.
    std::atomic<bool> done{false};
    std::thread ctrl_c([&] {
      for (int i = 0; i < 400 && !done; ++i) {
        if (fs::exists(out / "logs/000_spp=1_seed=0.log")) {
          std::this_thread::sleep_for(std::chrono::milliseconds(300));
          std::raise(SIGINT);
          return;
        }
        std::this_thread::sleep_for(std::chrono::milliseconds(50));
      }
    });
    CliResult r = run({"sweep", spec.string(), "--out", out.string(), "--jobs", "2"});
    done = true;
    ctrl_c.join();
    EXPECT_EQ(r.code, 130) << r.out << r.err;
    EXPECT_NE(r.out.find("interrupted"), std::string::npos) << r.out;
  }
  std::vector<Json> rows = results_of(out);
  ASSERT_EQ(rows.size(), 4u);
  int interrupted = 0, pending = 0;
  for (const Json& row : rows) {
    interrupted += row.at("status").as_string() == "interrupted";
    pending += row.at("status").as_string() == "pending";
  }
  EXPECT_EQ(interrupted, 2) << "the two runs in flight were stopped";
  EXPECT_EQ(pending, 2) << "no run started after the interrupt";
  // Nothing of the interrupted runs counts as finished; resuming completes the sweep.
  BinaryScope bin(nrlab_exe());
  CliResult r = run({"sweep", spec.string(), "--out", out.string(), "--jobs", "2"});
  ASSERT_EQ(r.code, 0) << r.out << r.err;
  EXPECT_NE(r.out.find("4 ok, 0 failed, 0 finished before"), std::string::npos) << r.out;
}

TEST(Sweep, ImageFitSweepReportsAccuracyAgainstTimeAndSize) {
  testing::ScratchDir dir;
  BinaryScope bin(nrlab_exe());
  const fs::path spec = dir.write(
      "fit.yaml",
      "name: fit_test\ncommand: train\n"
      "base: " + (testing::source_dir() / "configs/methods/image_fit.yaml").string() + "\n"
      "set: {data.resolution: [64, 64], train.batch_size: 1024, train.max_seconds: 0,\n"
      "      train.max_steps: 60, train.eval_every_seconds: 0, train.eval_every_steps: 20,\n"
      "      train.checkpoint_every_steps: 1000, model.encoding.finest_resolution: 64,\n"
      "      model.network.width: 16}\n"
      "axes: [{grid: {model.encoding.log2_hashmap_size: [8, 12]}}]\n"
      "resources: {threads: 1}\n");
  const fs::path out = dir / "sweep";
  CliResult r = run({"sweep", spec.string(), "--out", out.string()});
  ASSERT_EQ(r.code, 0) << r.out << r.err;
  std::vector<Json> rows = results_of(out);
  ASSERT_EQ(rows.size(), 2u);
  for (const Json& row : rows) {
    EXPECT_EQ(row.at("status").as_string(), "ok") << row.dump();
    EXPECT_GT(row.at("metric.psnr").as_number(), 10);
    EXPECT_EQ(row.at("steps").as_number(), 60);
  }
  EXPECT_GT(rows[1].at("parameters").as_number(), rows[0].at("parameters").as_number());
  r = run({"report", out.string()});
  ASSERT_EQ(r.code, 0) << r.err;
  for (const char* f : {"figures/pareto_time.png", "figures/pareto_model_size.png",
                        "figures/curves.png", "figures/metric_vs_log2_hashmap_size.png",
                        "images/p000_result.png"})
    EXPECT_TRUE(fs::exists(out / "report" / f)) << f;
  expect_browser_ok(out / "report/index.html", dir / "fit_report.png");
  // A single run's report: its curves and images.
  r = run({"report", (out / "runs" / rows[0].at("run").as_string()).string()});
  ASSERT_EQ(r.code, 0) << r.err;
  const fs::path run_report = out / "runs" / rows[0].at("run").as_string() / "report";
  EXPECT_TRUE(fs::exists(run_report / "figures/loss_vs_time.png"));
  EXPECT_TRUE(fs::exists(run_report / "figures/psnr_vs_time.png"));
  EXPECT_TRUE(fs::exists(run_report / "figures/throughput_vs_time.png"));
  // The evaluations as a table of accuracy against training time (steps 20, 40 and 60).
  const std::string html = read(run_report / "index.html");
  const size_t table = html.find("Evaluations during training");
  ASSERT_NE(table, std::string::npos);
  EXPECT_NE(html.find("<td>40</td>", table), std::string::npos);
  expect_browser_ok(run_report / "index.html", dir / "run_report.png");
  // Not a run or sweep folder.
  r = run({"report", dir.path().string()});
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("neither a run folder"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace nrlab
