// Checking a config is reading it, never building the run: a sweep of 50 NeRF runs over a
// dataset config that is not rendered yet is checked (`nrlab sweep SPEC --check`, the same
// check every sweep makes before its first run) without creating a file, rendering an image,
// building a model or changing the thread count, and a bad run among them is still caught.
// Counters prove it (methods.built, render.images), not time.
// nrlab-test-labels: integration
#include "core/base/parallel.h"
#include "core/base/stats.h"
#include "neural/train/method.h"
#include "tests/scripts/cli_test_util.h"

namespace nrlab {
namespace {

namespace fs = std::filesystem;
using testing::CliResult;
using testing::run_cli;

/// Every file below `dir`, as paths relative to it.
std::vector<std::string> files_below(const fs::path& dir) {
  std::vector<std::string> out;
  for (const auto& e : fs::recursive_directory_iterator(dir))
    out.push_back(fs::relative(e.path(), dir).string());
  std::sort(out.begin(), out.end());
  return out;
}

/// A sweep of 50 NeRF runs (random learning rates) over an uncached dataset config in `dir`.
fs::path nerf_sweep(const testing::ScratchDir& dir, const std::string& extra_set = "") {
  const fs::path src = testing::source_dir();
  dir.write("dataset.yaml", "parent: " + (src / "configs/datasets/benchmark_object.yaml").string() +
                                "\ndataset: {cache: " + (dir / "cache").string() + "}\n");
  return dir.write(
      "sweep.yaml",
      "name: nerf_check\ncommand: train\nbase: " + (src / "configs/methods/nerf_benchmark.yaml").string() +
          "\nset: {data.dataset: " + (dir / "dataset.yaml").string() + ", threads: 1" + extra_set +
          "}\naxes:\n  - random: {samples: 50, seed: 3, keys: {optimizer.lr: {log_uniform: [1.0e-3, 1.0e-1]}}}\n");
}

TEST(SweepCheck, FiftyNerfRunsOverAnUncachedDatasetBuildAndWriteNothing) {
  testing::ScratchDir dir;
  const fs::path spec = nerf_sweep(dir);
  const std::vector<std::string> before = files_below(dir.path());
  set_num_threads(2);
  reset_stats();
  CliResult r = run_cli({"sweep", spec.string(), "--check", "--out", (dir / "sweep").string()});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("50 runs checked"), std::string::npos) << r.out;
  EXPECT_EQ(files_below(dir.path()), before) << "checking created files";
  EXPECT_FALSE(fs::exists(dir / "cache")) << "the dataset must not be rendered by a check";
  EXPECT_EQ(counter("render.images").value(), 0);
  EXPECT_EQ(counter("methods.built").value(), 0);
  EXPECT_EQ(num_threads(), 2) << "the runs' threads: 1 must not be applied by a check";

  // The counters do count: building one method from the same kind of config counts it.
  Config cfg = Config::load(testing::source_dir() / "configs/methods/nerf_benchmark.yaml", "train");
  cfg.apply_overrides({"data.dataset=\"\"",
                       "data.path=" + (testing::source_dir() / "datasets/fixtures/tiny_object").string(),
                       "model.encoding.log2_hashmap_size=12", "occupancy.resolution=16"});
  neural::create_method(cfg);
  EXPECT_EQ(counter("methods.built").value(), 1);
  set_num_threads(0);
}

TEST(SweepCheck, AnInvalidRunIsStillCaughtWithoutBuildingAnything) {
  testing::ScratchDir dir;
  const fs::path spec = nerf_sweep(dir, ", model.encoding.n_levls: 8");
  reset_stats();
  CliResult r = run_cli({"sweep", spec.string(), "--check"});
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("n_levls"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("did you mean 'n_levels'"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir / "cache"));
  EXPECT_EQ(counter("methods.built").value(), 0);
}

}  // namespace
}  // namespace nrlab
