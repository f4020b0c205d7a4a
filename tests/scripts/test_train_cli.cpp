// nrlab train / eval end to end on image_fit with an image the test writes: training beats the
// untrained model by a wide margin, eval reproduces the final metrics from the checkpoint,
// --resume continues the run, and bad input fails with exit code 2 and no output folder.
// nrlab-test-labels: integration
#include <fstream>

#include "core/base/json.h"
#include "core/base/log.h"
#include "core/image/image_io.h"
#include "core/image/test_pattern.h"
#include "scripts/cli/cli.h"
#include "tests/scripts/cli_test_util.h"
#include "tests/testing/testing.h"

namespace nrlab {
namespace {

namespace fs = std::filesystem;

using testing::CliResult;

CliResult run(std::vector<std::string> args) {
  return testing::run_cli(std::move(args));
}

/// A small image_fit run on `image`: a 2^12-entry grid up to the image's resolution.
std::vector<std::string> train_args(const fs::path& image, const fs::path& out, int steps) {
  return {"train",
          (testing::source_dir() / "configs/methods/image_fit.yaml").string(),
          "data.image=" + image.string(),
          "model.encoding.log2_hashmap_size=12",
          "model.encoding.n_levels=8",
          "model.encoding.finest_resolution=64",
          "model.network.width=32",
          "train.batch_size=2048",
          "train.max_seconds=0",
          "train.eval_every_seconds=0",
          "train.checkpoint_every_steps=50",
          "train.progress=false",
          "train.max_steps=" + std::to_string(steps),
          "--threads",
          "1",
          "--out",
          out.string()};
}

double summary_metric(const fs::path& dir, const std::string& name) {
  return Json::parse_file((dir / "summary.json").string()).at("metrics").at(name).as_number();
}

class TrainCli : public ::testing::Test {
 protected:
  void SetUp() override {
    // A 64 x 64 colour checkerboard: sharp edges a small grid can learn in a few hundred steps.
    image = dir / "target.png";
    write_image(image, make_test_pattern("checker", 64, 64));
  }
  testing::ScratchDir dir;
  fs::path image;
};

TEST_F(TrainCli, ImageFitTrainsEvaluatesAndResumes) {
  // Untrained (one step) against 300 steps.
  CliResult untrained = run(train_args(image, dir / "untrained", 1));
  ASSERT_EQ(untrained.code, 0) << untrained.err;
  CliResult r = run(train_args(image, dir / "run", 300));
  ASSERT_EQ(r.code, 0) << r.err;
  const double psnr0 = summary_metric(dir / "untrained", "psnr");
  const double psnr = summary_metric(dir / "run", "psnr");
  // The margin: an untrained network predicts near-constant colour (about 6-8 dB here); the
  // trained one must be at least 15 dB better.
  EXPECT_GT(psnr, psnr0 + 15.0) << "untrained " << psnr0 << " dB, trained " << psnr << " dB";
  for (const char* f : {"config.yaml", "metrics.jsonl", "reconstruction.png", "reference.png",
                        "error_map.png", "summary.json", "checkpoints/step_000000300.pt"})
    EXPECT_TRUE(fs::exists(dir / "run" / f)) << f;
  EXPECT_EQ(Json::parse_file((dir / "run/summary.json").string()).at("status").as_string(), "ok");

  // nrlab eval recomputes the final metrics from the newest checkpoint.
  CliResult e = run({"eval", (dir / "run").string()});
  ASSERT_EQ(e.code, 0) << e.err;
  Json ev = Json::parse_file((dir / "run/eval/eval.json").string());
  EXPECT_DOUBLE_EQ(ev.at("psnr").as_number(), psnr);
  EXPECT_EQ(ev.at("step").as_int(), 300);
  EXPECT_TRUE(fs::exists(dir / "run/eval/reconstruction.png"));

  // --resume continues from step 300 to 400; metrics.jsonl keeps increasing steps.
  CliResult resumed = run({"train", "--resume", (dir / "run").string(), "train.max_steps=400"});
  ASSERT_EQ(resumed.code, 0) << resumed.err;
  Json s = Json::parse_file((dir / "run/summary.json").string());
  EXPECT_EQ(s.at("steps").as_int(), 400);
  std::ifstream in(dir / "run/metrics.jsonl");
  std::string line;
  int64_t last_train_step = 0;
  while (std::getline(in, line)) {
    Json j = Json::parse(line);
    if (j.at("kind").as_string() != "train") continue;
    EXPECT_GT(j.at("step").as_int(), last_train_step);
    last_train_step = j.at("step").as_int();
  }
  EXPECT_EQ(last_train_step, 400);
}

TEST_F(TrainCli, BadInputFailsBeforeAnyOutput) {
  auto args = train_args(dir / "missing.png", dir / "out1", 10);
  CliResult missing = run(args);
  EXPECT_EQ(missing.code, 2);
  EXPECT_NE(missing.err.find("missing.png"), std::string::npos) << missing.err;
  EXPECT_FALSE(fs::exists(dir / "out1"));

  Image nan_image(8, 8, 3, 0.5f);
  nan_image.at(3, 4, 1) = std::numeric_limits<float>::quiet_NaN();
  write_image(dir / "nan.exr", nan_image);
  CliResult nan = run(train_args(dir / "nan.exr", dir / "out2", 10));
  EXPECT_EQ(nan.code, 2);
  EXPECT_NE(nan.err.find("NaN"), std::string::npos) << nan.err;
  EXPECT_FALSE(fs::exists(dir / "out2"));

  auto typo = train_args(image, dir / "out3", 10);
  typo.push_back("train.max_step=5");
  CliResult t = run(typo);
  EXPECT_EQ(t.code, 2);
  EXPECT_NE(t.err.find("did you mean 'max_steps'"), std::string::npos) << t.err;
  EXPECT_FALSE(fs::exists(dir / "out3"));

  CliResult no_run = run({"eval", (dir / "nowhere").string()});
  EXPECT_EQ(no_run.code, 2);
  CliResult no_ckpt = run({"train", "--resume", dir.path().string()});
  EXPECT_EQ(no_ckpt.code, 2);
}

}  // namespace
}  // namespace nrlab
