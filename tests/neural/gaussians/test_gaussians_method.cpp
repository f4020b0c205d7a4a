// The gaussians method end to end on the checked-in tiny dataset (datasets/fixtures/tiny_object:
// 16 training and 4 test views at 32 x 32): training beats the untrained model by a wide
// margin while densification changes the Gaussian count; a run stopped at a checkpoint and
// resumed reaches the same parameters as one that never stopped (densification and optimizer
// state included); evaluation writes a .ply that reads back as the model; bad configs fail.
// nrlab-test-labels: integration
#include "core/base/error.h"
#include "core/base/log.h"
#include "core/base/parallel.h"
#include "neural/gaussians/gaussian_ply.h"
#include "neural/train/method.h"
#include "neural/train/trainer.h"
#include "tests/testing/testing.h"

namespace nrlab::neural {
namespace {

Config smoke_config(const std::vector<std::string>& overrides = {}) {
  Config cfg = Config::load(testing::source_dir() / "configs/methods/gaussians_benchmark.yaml", "train");
  cfg.apply_overrides({"data.dataset=\"\"",
                       "data.path=" + (testing::source_dir() / "datasets/fixtures/tiny_object").string(),
                       "init.random_count=3000", "densify.start=50", "densify.every=50",
                       "densify.reset_every=150", "model.sh_degree_interval=100", "threads=2"});
  cfg.apply_overrides(overrides);
  return cfg;
}

double metric_of(const EvalOutput& e, const std::string& name) {
  for (const auto& [k, v] : e.metrics)
    if (k == name) return v;
  return -1;
}

TEST(GaussiansMethod, TrainingOnTheTinyDatasetBeatsTheUntrainedModelByAWideMargin) {
  set_log_level(LogLevel::Warn);
  Config cfg = smoke_config();
  Trainer trainer(cfg, create_method(cfg), 0);
  torch::NoGradGuard no_grad_for_eval;
  const EvalOutput before = trainer.evaluate({});
  {
    torch::GradMode::set_enabled(true);
    for (int i = 0; i < 250; ++i) ASSERT_TRUE(trainer.step());
    torch::GradMode::set_enabled(false);
  }
  const EvalOutput after = trainer.evaluate({});
  set_log_level(LogLevel::Info);
  // Untrained: random colours over the box, about 9 dB; 250 steps reach about 30 dB.
  const double p0 = metric_of(before, "psnr"), p1 = metric_of(after, "psnr");
  EXPECT_LT(p0, 15);
  EXPECT_GT(p1, p0 + 12) << "before " << p0 << " dB, after " << p1 << " dB";
  EXPECT_GT(p1, 26);
  EXPECT_GT(metric_of(after, "ssim"), 0.9);
  // Densification and pruning changed the count.
  EXPECT_NE(metric_of(after, "gaussians"), metric_of(before, "gaussians"));
  std::printf("[ measured ] tiny dataset: %.2f dB -> %.2f dB, %g -> %g Gaussians\n", p0, p1,
              metric_of(before, "gaussians"), metric_of(after, "gaussians"));
}

TEST(GaussiansMethod, AResumedRunReachesTheSameParameters) {
  set_log_level(LogLevel::Warn);
  const int before = num_threads();
  // Steps 50 and 100 densify, 150 resets opacities: the checkpoint at 80 lies between.
  Config cfg = smoke_config({"threads=1"});
  set_num_threads(1);
  testing::ScratchDir dir;
  auto parameters = [](Trainer& t) {
    std::vector<torch::Tensor> out;
    for (const auto& p : t.method().model().parameters()) out.push_back(p.detach().clone());
    return out;
  };
  std::vector<torch::Tensor> straight;
  {
    torch::manual_seed(0);
    Trainer t(cfg, create_method(cfg), 0);
    for (int i = 0; i < 160; ++i) ASSERT_TRUE(t.step());
    straight = parameters(t);
  }
  {
    torch::manual_seed(0);
    Trainer t(cfg, create_method(cfg), 0);
    for (int i = 0; i < 80; ++i) ASSERT_TRUE(t.step());
    t.save_checkpoint(dir / "step80.pt");
  }
  torch::manual_seed(0);
  Trainer resumed(cfg, create_method(cfg), 0);
  resumed.load_checkpoint(dir / "step80.pt");
  for (int i = 80; i < 160; ++i) ASSERT_TRUE(resumed.step());
  const std::vector<torch::Tensor> after = parameters(resumed);
  ASSERT_EQ(after.size(), straight.size());
  for (size_t k = 0; k < after.size(); ++k) {
    ASSERT_EQ(after[k].sizes(), straight[k].sizes()) << k;
    EXPECT_TRUE(torch::equal(after[k], straight[k])) << "parameter " << k;
  }
  set_num_threads(before);
  set_log_level(LogLevel::Info);
}

TEST(GaussiansMethod, EvaluationWritesAPlyThatReadsBackAsTheModel) {
  set_log_level(LogLevel::Warn);
  testing::ScratchDir dir;
  Config cfg = smoke_config({"train.max_steps=120", "train.max_seconds=0", "train.progress=false",
                             "train.eval_at_seconds=[]"});
  Trainer trainer(cfg, create_method(cfg), 0);
  const EvalOutput e = trainer.train(dir / "run");
  set_log_level(LogLevel::Info);
  const GaussianCloud cloud = read_gaussian_ply(dir / "run/gaussians.ply");
  EXPECT_EQ(static_cast<double>(cloud.count), metric_of(e, "gaussians"));
  EXPECT_EQ(cloud.sh_degree, 3);
  const auto params = trainer.method().model().named_parameters();
  const torch::Tensor means = params["means"];
  ASSERT_EQ(means.size(0), cloud.count);
  EXPECT_EQ(means[5][1].item<float>(), cloud.positions[5 * 3 + 1]);
  EXPECT_EQ(params["opacity_logits"][7].item<float>(), cloud.opacity_logits[7]);
  EXPECT_EQ(params["sh_rest"][3][4][2].item<float>(), cloud.sh[(3 * 16 + 5) * 3 + 2]);
}

TEST(GaussiansMethod, BadConfigsFailNamingTheKey) {
  auto fails_with = [](const std::vector<std::string>& overrides, const std::string& key) {
    Config cfg = smoke_config(overrides);
    try {
      read_method(cfg);
      for (const char* section : {"data", "init", "model", "raster", "densify", "loss", "eval"})
        cfg.child(section).check_unused();
      ADD_FAILURE() << "no error for " << key;
    } catch (const ConfigError& e) {
      EXPECT_NE(std::string(e.what()).find(key), std::string::npos) << key << ": " << e.what();
    }
  };
  fails_with({"raster.alpha_max=1"}, "alpha_max");
  fails_with({"densify.stop=10"}, "stop");
  fails_with({"model.sh_degree=4"}, "sh_degree");
  fails_with({"init.points=/no/such/points.ply"}, "points");
  fails_with({"densify.grad_treshold=1"}, "grad_treshold");
}

}  // namespace
}  // namespace nrlab::neural
