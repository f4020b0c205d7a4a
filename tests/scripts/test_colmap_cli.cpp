// Photos -> COLMAP -> NeRF through the nrlab binary, as a user runs it: `nrlab dataset` renders
// a small set of the colmap_object scene, `nrlab colmap --reference` runs the real COLMAP on
// its train images and compares the poses with the true ones, and `nrlab train` accepts the
// dataset (a few steps, evaluated on the true test views moved into COLMAP's frame). About
// 40 s on 2 cores, half of it COLMAP.
// nrlab-test-labels: integration
#include "core/base/format.h"
#include "core/base/fs.h"
#include "core/base/json.h"
#include "tests/scripts/cli_test_util.h"
#include "tests/testing/testing.h"

namespace nrlab {
namespace {

namespace fs = std::filesystem;

using testing::nrlab_exe;
using testing::shell;

TEST(ColmapCli, RenderedViewsBecomeADatasetThatTrainAccepts) {
  ASSERT_EQ(shell("command -v colmap").first, 0) << "COLMAP is missing: scripts/install-deps.sh installs it";
  testing::ScratchDir dir;
  const std::string exe = nrlab_exe().string();
  const fs::path render = dir / "render", ds = dir / "ds";
  auto [rc, out] = shell(format(
      "{} dataset {} --out {} film.resolution=[240,180] sampler.spp=8 dataset.splits.train=32 "
      "dataset.splits.val=1 dataset.splits.test=2 --log-level warn",
      exe, (testing::source_dir() / "configs/datasets/colmap_object.yaml").string(), render.string()));
  ASSERT_EQ(rc, 0) << out;
  std::tie(rc, out) = shell(format("{} colmap {} --out {} --camera-model PINHOLE --reference {} --log-level warn",
                                   exe, (render / "train").string(), ds.string(), render.string()));
  ASSERT_EQ(rc, 0) << out;
  // 32 views of 240 x 180 (a quarter of the benchmark's pixels): this set registered 32 of 32
  // here with 0.26% position RMS and 0.13 degrees mean rotation error; the margins below allow
  // for COLMAP's multi-threaded mapper not repeating itself exactly.
  const Json info = Json::parse_file((ds / "colmap.json").string());
  EXPECT_GE(info.at("registered_images").as_int(), 30) << out;
  EXPECT_EQ(info.at("total_images").as_int(), 32);
  EXPECT_EQ(info.at("colmap_version").as_string(), "3.8");
  const Json& ref = info.at("reference");
  EXPECT_EQ(ref.at("matched").as_int(), info.at("registered_images").as_int());
  EXPECT_LT(ref.at("position_rms_percent_of_radius").as_number(), 1.0) << info.dump(2);
  EXPECT_LT(ref.at("rotation_error_mean_deg").as_number(), 0.5) << info.dump(2);
  EXPECT_LT(ref.at("rotation_error_max_deg").as_number(), 1.5) << info.dump(2);
  EXPECT_LT(ref.at("focal_error_mean_percent").as_number(), 1.0) << info.dump(2);
  for (const char* f : {"transforms.json", "transforms_train.json", "transforms_test.json", "points3D.ply",
                        "colmap/logs/feature_extractor.log", "colmap/logs/exhaustive_matcher.log",
                        "colmap/logs/mapper.log", "colmap/logs/image_undistorter.log",
                        "reference/transforms_train.json", "reference_test/r_000.png"})
    EXPECT_TRUE(fs::exists(ds / f)) << f;
  // nrlab train takes it: a few steps on COLMAP's poses, evaluated on the true test views.
  std::tie(rc, out) = shell(format(
      "{} train {} data.path={} train.max_steps=8 train.max_seconds=0 'train.eval_at_seconds=[]' "
      "train.batch_size=512 train.samples_per_batch=8192 train.progress=false --out {} --log-level warn",
      exe, (testing::source_dir() / "configs/methods/nerf_colmap.yaml").string(), ds.string(),
      (dir / "run").string()));
  ASSERT_EQ(rc, 0) << out;
  const Json summary = Json::parse_file((dir / "run" / "summary.json").string());
  EXPECT_EQ(summary.at("status").as_string(), "ok");
  EXPECT_TRUE(summary.at("metrics").at("psnr").is_number()) << summary.dump(2);
}

}  // namespace
}  // namespace nrlab
