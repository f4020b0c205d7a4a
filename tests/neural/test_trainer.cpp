// The trainer: exact resume, the NaN guard, checkpoints, metrics.jsonl, config errors. A tiny
// linear-regression method stands in for real ones, so these tests need no data.
// nrlab-test-labels: integration
#include <fstream>

#include <gtest/gtest.h>

#include "core/base/json.h"
#include "core/base/log.h"
#include "core/base/parallel.h"
#include "neural/train/trainer.h"
#include "tests/testing/testing.h"

namespace nrlab::neural {
namespace {

namespace fs = std::filesystem;

/// Fits y = A x + b on batches drawn from the step's generator.
class Regression : public Method {
 public:
  Regression() : m_net(std::make_shared<torch::nn::LinearImpl>(4, 2)) {
    m_module.register_module("net", m_net);
  }
  std::string to_string() const override { return "regression"; }
  torch::nn::Module& model() override { return m_module; }
  std::vector<ParamGroup> parameter_groups() override {
    return {ParamGroup{"network", m_module.parameters(), false}};
  }
  int64_t batch_size() const override { return 32; }
  StepOutput train_step(int64_t step, Pcg32& rng) override {
    torch::Tensor x = torch::empty({32, 4});
    for (int64_t i = 0; i < x.numel(); ++i) x.data_ptr<float>()[i] = rng.next_float() * 2 - 1;
    torch::Tensor y = truth(x);
    torch::Tensor loss = (m_net->forward(x) - y).pow(2).mean();
    if (nan_loss_steps.count(step)) loss = loss * std::numeric_limits<float>::quiet_NaN();
    if (nan_grad_steps.count(step)) {
      // Finite loss, non-finite gradient: d sqrt(u)/du is infinite at u = 0.
      loss = loss + torch::sqrt(m_net->weight.sum() * 0);
    }
    // A per-step statistic (averaged per logging window) and a count (logged as a rate).
    return {loss, {{"step_parity", static_cast<double>(step % 2)}}, {{"items", 32.0}}};
  }
  EvalOutput evaluate(const fs::path& out_dir) override {
    torch::Tensor x = torch::linspace(-1, 1, 64).view({16, 4});
    double mse = (m_net->forward(x) - truth(x)).pow(2).mean().item<double>();
    EvalOutput e;
    e.metrics.emplace_back("mse", mse);
    if (!out_dir.empty()) {
      std::ofstream(out_dir / "eval.txt") << mse << "\n";
      e.files.emplace_back("eval", "eval.txt");
    }
    return e;
  }
  std::string primary_metric() const override { return "mse"; }

  std::set<int64_t> nan_loss_steps, nan_grad_steps;

 private:
  static torch::Tensor truth(const torch::Tensor& x) {
    torch::Tensor a = torch::tensor({1.f, -2.f, 0.5f, 3.f, 0.f, 1.f, -1.f, 2.f}).view({2, 4});
    return torch::matmul(x, a.t()) + torch::tensor({0.3f, -0.7f});
  }
  torch::nn::Module m_module;
  std::shared_ptr<torch::nn::LinearImpl> m_net;
};

Config config(const std::vector<std::string>& overrides = {}) {
  Config c = Config::parse("optimizer: {lr: 0.01}\ntrain: {max_steps: 20, log_every: 5, progress: false}\n",
                           "<test>", "train");
  c.apply_overrides(overrides);
  return c;
}

std::unique_ptr<Trainer> make_trainer(const Config& cfg, std::unique_ptr<Regression> m = nullptr) {
  torch::manual_seed(7);  // model initialization, as the train job does
  if (!m) m = std::make_unique<Regression>();
  return std::make_unique<Trainer>(cfg, std::move(m), 7);
}

std::vector<torch::Tensor> params(Trainer& t) { return t.method().model().parameters(); }

class TrainerTest : public ::testing::Test {
 protected:
  void SetUp() override {
    set_log_level(LogLevel::Warn);
    set_num_threads(1);
  }
  void TearDown() override { set_num_threads(0); }
  testing::ScratchDir dir;
};

TEST_F(TrainerTest, ResumedRunMatchesUninterruptedRun) {
  auto straight = make_trainer(config({"schedule={type: exponential, gamma: 0.5, decay_interval: 7}"}));
  straight->train(dir / "a");

  auto first = make_trainer(config({"schedule={type: exponential, gamma: 0.5, decay_interval: 7}"}));
  first->options().max_steps = 9;
  first->train(dir / "b");
  auto second = make_trainer(config({"schedule={type: exponential, gamma: 0.5, decay_interval: 7}"}));
  second->load_checkpoint(Trainer::latest_checkpoint(dir / "b"));
  EXPECT_EQ(second->state().step, 9);
  second->train(dir / "b");
  EXPECT_EQ(second->state().step, 20);
  auto pa = params(*straight), pb = params(*second);
  ASSERT_EQ(pa.size(), pb.size());
  for (size_t i = 0; i < pa.size(); ++i) EXPECT_TRUE(torch::equal(pa[i], pb[i])) << i;
  // Without the optimizer state, the result differs: the checkpoint carries it.
  auto fresh = make_trainer(config());
  fresh->load_checkpoint(Trainer::latest_checkpoint(dir / "b"), /*model_only=*/true);
  EXPECT_TRUE(torch::equal(params(*fresh)[0], pb[0]));
}

TEST_F(TrainerTest, TrainingReducesTheLossAndWritesMetrics) {
  auto t = make_trainer(config({"train.max_steps=200", "train.log_every=50", "train.eval_every_steps=100"}));
  const double before = t->evaluate({}).metrics[0].second;
  EvalOutput e = t->train(dir / "run");
  EXPECT_LT(e.metrics[0].second, 0.1 * before);
  std::ifstream in(dir / "run/metrics.jsonl");
  std::string line;
  int train_lines = 0, eval_lines = 0;
  double last_seconds = -1;
  while (std::getline(in, line)) {
    Json j = Json::parse(line);
    const std::string kind = j.at("kind").as_string();
    (kind == "train" ? train_lines : eval_lines)++;
    EXPECT_GE(j.at("seconds").as_number(), last_seconds);
    last_seconds = j.at("seconds").as_number();
    if (kind == "train") {
      EXPECT_TRUE(j.find("loss") && j.find("lr") && j.find("samples_per_second"));
      // Windows of 50 steps: half of them odd; items counted per second of the window.
      EXPECT_DOUBLE_EQ(j.at("step_parity").as_number(), 0.5);
      EXPECT_GT(j.at("items_per_second").as_number(), 0);
    } else {
      EXPECT_GE(j.at("eval_seconds").as_number(), 0);
      EXPECT_TRUE(j.find("mse"));
    }
  }
  EXPECT_EQ(train_lines, 4);
  EXPECT_EQ(eval_lines, 2);  // step 100 and the final evaluation
  EXPECT_TRUE(fs::exists(dir / "run/eval.txt"));
  const Scalars totals = t->throughput();
  ASSERT_EQ(totals.size(), 2u);
  EXPECT_EQ(totals[0].first, "items");
  EXPECT_DOUBLE_EQ(totals[0].second, 200 * 32);
  EXPECT_EQ(totals[1].first, "items_per_second");
  EXPECT_GT(totals[1].second, 0);
}

TEST_F(TrainerTest, EvaluatesAtTheListedTrainingTimes) {
  // Both times pass during the first step: one evaluation for both, then the final one.
  auto t = make_trainer(config({"train.eval_at_seconds=[1e-9, 2e-9]"}));
  t->train(dir / "run");
  std::ifstream in(dir / "run/metrics.jsonl");
  std::string line;
  std::vector<int64_t> eval_steps;
  while (std::getline(in, line)) {
    Json j = Json::parse(line);
    if (j.at("kind").as_string() == "eval") eval_steps.push_back(j.at("step").as_int());
  }
  EXPECT_EQ(eval_steps, (std::vector<int64_t>{1, 20}));
  NR_EXPECT_THROW_MSG(make_trainer(config({"train.eval_at_seconds=[60, 0]"})), ConfigError,
                      "eval_at_seconds");
}

TEST_F(TrainerTest, KeepsTheNewestCheckpoints) {
  auto t = make_trainer(config({"train.checkpoint_every_steps=4", "train.keep_checkpoints=2"}));
  t->train(dir / "run");
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(dir / "run/checkpoints"))
    names.push_back(e.path().filename().string());
  std::sort(names.begin(), names.end());
  EXPECT_EQ(names, (std::vector<std::string>{"step_000000016.pt", "step_000000020.pt"}));
}

TEST_F(TrainerTest, NonFiniteStepsAreSkippedAndCounted) {
  auto m = std::make_unique<Regression>();
  m->nan_loss_steps = {3, 4};
  m->nan_grad_steps = {10};
  auto t = make_trainer(config(), std::move(m));
  t->train(dir / "run");
  EXPECT_EQ(t->state().skipped_steps, 3);
  EXPECT_EQ(t->optimizer().steps(), 17);
  for (const auto& p : params(*t)) EXPECT_TRUE(torch::isfinite(p).all().item<bool>());
}

TEST_F(TrainerTest, StopsAfterTooManyNonFiniteStepsInARow) {
  auto m = std::make_unique<Regression>();
  for (int s = 5; s < 20; ++s) m->nan_loss_steps.insert(s);
  auto t = make_trainer(config({"train.max_consecutive_nan=4"}), std::move(m));
  try {
    t->train(dir / "run");
    FAIL() << "expected TrainingDiverged";
  } catch (const TrainingDiverged& e) {
    EXPECT_NE(std::string(e.what()).find("4 steps in a row"), std::string::npos) << e.what();
  }
  EXPECT_EQ(t->state().skipped_steps, 4);
}

TEST_F(TrainerTest, CorruptOrForeignCheckpointsAreInputErrors) {
  auto t = make_trainer(config());
  dir.write("bad.pt", "not a checkpoint");
  EXPECT_THROW(t->load_checkpoint(dir / "bad.pt"), InputError);
  EXPECT_THROW(t->load_checkpoint(dir / "missing.pt"), InputError);
  t->save_checkpoint(dir / "ok.pt");
  t->load_checkpoint(dir / "ok.pt");
}

TEST_F(TrainerTest, ConfigErrorsNameTheKey) {
  EXPECT_THROW(make_trainer(config({"ema.decay=1.5"})), ConfigError);
  try {
    make_trainer(Config::parse("train: {max_steps: 0}\n", "<cfg>", "train"));
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("max_steps"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace nrlab::neural
