// The NeRF method end to end on the checked-in tiny dataset (datasets/fixtures/tiny_object:
// 16 training and 4 test views at 32 x 32): a few hundred steps take the test PSNR from an
// untrained model's to well above it, the occupancy grid culls empty space while keeping the
// object, and a dataset without intrinsics or with a bad data section fails clearly.
// nrlab-test-labels: integration
#include "core/base/error.h"
#include "core/base/fs.h"
#include "core/base/json.h"
#include "core/base/log.h"
#include "neural/encoding/encoding.h"
#include "neural/nerf/nerf_model.h"
#include "neural/network/mlp.h"
#include "neural/train/method.h"
#include "neural/train/trainer.h"
#include "tests/testing/testing.h"

namespace nrlab::neural {
namespace {

Config smoke_config(const std::vector<std::string>& overrides = {}) {
  Config cfg = Config::load(testing::source_dir() / "configs/methods/nerf_benchmark.yaml", "train");
  cfg.apply_overrides({"data.dataset=\"\"",
                       "data.path=" + (testing::source_dir() / "datasets/fixtures/tiny_object").string(),
                       "model.encoding.log2_hashmap_size=14", "model.encoding.n_levels=8",
                       "model.encoding.finest_resolution=128", "occupancy.resolution=32",
                       "march.steps_per_diagonal=256", "train.batch_size=1024",
                       "train.samples_per_batch=32768", "threads=2"});
  cfg.apply_overrides(overrides);
  return cfg;
}

/// An evaluation's metric by name (-1 when missing).
double metric_of(const EvalOutput& e, const std::string& name) {
  for (const auto& [k, v] : e.metrics)
    if (k == name) return v;
  return -1;
}
double psnr_of(const EvalOutput& e) { return metric_of(e, "psnr"); }
double ssim_of(const EvalOutput& e) { return metric_of(e, "ssim"); }

TEST(Nerf, TrainingOnTheTinyDatasetBeatsTheUntrainedModelByAWideMargin) {
  set_log_level(LogLevel::Warn);
  Config cfg = smoke_config();
  Trainer trainer(cfg, create_method(cfg), 0);
  torch::NoGradGuard no_grad_for_eval;
  const double before = psnr_of(trainer.evaluate({}));
  {
    torch::GradMode::set_enabled(true);
    for (int i = 0; i < 250; ++i) ASSERT_TRUE(trainer.step());
    torch::GradMode::set_enabled(false);
  }
  const double after = psnr_of(trainer.evaluate({}));
  set_log_level(LogLevel::Info);
  // Untrained: about 13 dB (the background and a grey haze); 250 steps reach about 30 dB.
  EXPECT_LT(before, 18);
  EXPECT_GT(after, before + 10) << "before " << before << " dB, after " << after << " dB";
  EXPECT_GT(after, 26);
}

// The fused MLP is the default; LibTorch's layers are the reference. Both start from the same
// weights (same seed) and see the same batches; float32 rounding differs (FMA order), so the
// runs drift apart, but the metrics after a fixed number of steps agree within 0.5 dB PSNR and
// 0.01 SSIM. Observed over four seeds: differences of 0.00 to 0.15 dB, while the seeds
// themselves spread over 1.6 dB (29.9 to 31.5 dB).
TEST(Nerf, TheFusedAndTheReferenceMlpGiveTheSameMetrics) {
  set_log_level(LogLevel::Warn);
  auto train = [](const std::string& implementation) {
    Config cfg = smoke_config({"model.density_network.implementation=" + implementation,
                               "model.color_network.implementation=" + implementation});
    torch::manual_seed(0);  // the same initial weights for both
    Trainer trainer(cfg, create_method(cfg), 0);
    for (int i = 0; i < 150; ++i) EXPECT_TRUE(trainer.step());
    torch::NoGradGuard no_grad;
    return trainer.evaluate({});
  };
  const EvalOutput fused = train("fused"), reference = train("torch");
  set_log_level(LogLevel::Info);
  const std::string seen = format("fused {:.3f} dB / {:.4f}, torch {:.3f} dB / {:.4f}", psnr_of(fused),
                                  ssim_of(fused), psnr_of(reference), ssim_of(reference));
  EXPECT_GT(psnr_of(reference), 24) << seen;
  EXPECT_NEAR(psnr_of(fused), psnr_of(reference), 0.5) << seen;
  EXPECT_NEAR(ssim_of(fused), ssim_of(reference), 0.01) << seen;
  std::printf("[ measured ] %s\n", seen.c_str());
}

TEST(Nerf, CheckpointsKeepTheOccupancyGridAndEvaluationWritesEveryView) {
  set_log_level(LogLevel::Warn);
  testing::ScratchDir dir;
  Config cfg = smoke_config({"train.max_steps=40", "train.max_seconds=0", "train.progress=false",
                             "train.eval_every_seconds=0"});
  Trainer trainer(cfg, create_method(cfg), 0);
  const EvalOutput trained = trainer.train(dir / "run");
  // Every test view: prediction, error map, depth (EXR and picture), and their metrics.
  for (const char* name : {"r_000", "r_001", "r_002", "r_003"})
    for (const char* suffix : {".png", "_error.png", "_depth.exr", "_depth.png"})
      EXPECT_TRUE(std::filesystem::exists(dir / "run/views" / (std::string(name) + suffix))) << name << suffix;
  const Json views = Json::parse(read_file(dir / "run/views/views.json"));
  ASSERT_EQ(views.at("views").as_array().size(), 4u);
  EXPECT_EQ(views.at("split").as_string(), "test");

  // A model restored from the checkpoint marches through the same grid: the same images.
  Trainer restored(cfg, create_method(cfg), 0);
  restored.load_checkpoint(Trainer::latest_checkpoint(dir / "run"), /*model_only=*/true);
  const EvalOutput again = restored.evaluate({});
  EXPECT_EQ(psnr_of(again), psnr_of(trained));
  // A grid of another resolution does not fit the checkpoint.
  Config other = smoke_config({"occupancy.resolution=16"});
  Trainer mismatched(other, create_method(other), 0);
  NR_EXPECT_THROW_MSG(mismatched.load_checkpoint(Trainer::latest_checkpoint(dir / "run")), InputError,
                      "occupancy grid");
  set_log_level(LogLevel::Info);
}

TEST(Nerf, BadDataSectionsFailBeforeTraining) {
  NR_EXPECT_THROW_MSG(create_method(smoke_config({"data.dataset=other.yaml"})), ConfigError,
                      "not both");
  NR_EXPECT_THROW_MSG(create_method(smoke_config({"data.path=/nonexistent"})), InputError,
                      "no transforms");
  NR_EXPECT_THROW_MSG(create_method(smoke_config({"data.box=[0,0,0,0,1,1]"})), ConfigError, "box");
}

TEST(NerfModel, TheColourNetworkSeesTheDirectionEncodingOfUnitViewDirections) {
  // The direction encoding (spherical harmonics: the basis on the unit sphere) must be given
  // the unit view direction itself. The model once passed (d + 1) / 2, a point off the sphere,
  // so the colour network saw SH polynomials of the wrong points; this compares the model's
  // colour with the networks applied by hand to the encoding of d.
  torch::manual_seed(3);
  auto sh = create_encoding(Config::parse("type: spherical_harmonics\ndegree: 4\n", "<test>", "encoding"), 3);
  auto identity = create_encoding(Config::parse("type: identity\n", "<test>", "encoding"), 3);
  auto position = create_encoding(Config::parse("type: frequency\nn_frequencies: 2\n", "<test>", "encoding"), 3);
  const Config net = Config::parse("width: 16\nn_hidden_layers: 1\n", "<test>", "network");
  constexpr int kF = NerfModel::kGeometryFeatures;
  for (const EncodingPtr& dir : {sh, identity}) {
    auto density = create_mlp(net, position->out_dim(), kF);
    auto color = create_mlp(net, kF + dir->out_dim(), 3);
    NerfModel model(position, density, dir, color);
    torch::NoGradGuard no_grad;
    torch::Tensor d = torch::randn({64, 3});
    d = d / d.norm(2, 1, true);
    const torch::Tensor g = torch::randn({64, kF});
    const torch::Tensor expected = torch::sigmoid(color->forward(torch::cat({g, dir->forward(d)}, 1)));
    EXPECT_TRUE(torch::equal(model.color(g, d), expected)) << dir->to_string();
  }
}

}  // namespace
}  // namespace nrlab::neural
