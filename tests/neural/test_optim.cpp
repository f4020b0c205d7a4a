// Optimizers, schedules and EMA: Adam and SGD against LibTorch's own, row-lazy grid updates,
// per-group settings, state round trips, NaN detection.
// nrlab-test-labels: unit
#include <gtest/gtest.h>

#include "core/base/parallel.h"
#include "neural/optim/ema.h"
#include "neural/optim/optimizer.h"
#include "neural/optim/schedule.h"

namespace nrlab::neural {
namespace {

Config cfg(const std::string& yaml) { return Config::parse(yaml, "<test>", "train"); }

/// A fixed smooth loss of p, with a different target per step.
torch::Tensor loss_of(const torch::Tensor& p, int step) {
  torch::manual_seed(100 + step);
  torch::Tensor target = torch::randn(p.sizes());
  return ((p - target) * (p - target) * torch::arange(p.numel()).view(p.sizes()).add(1)).sum();
}

/// `steps` steps of our optimizer on `ours` and LibTorch's `ref` on `theirs`, same losses.
void run_side_by_side(Optimizer& opt, const torch::Tensor& ours, torch::optim::Optimizer& ref,
                      const torch::Tensor& theirs, int steps) {
  for (int step = 0; step < steps; ++step) {
    opt.zero_grad();
    loss_of(ours, step).backward();
    opt.step(1.0);
    ref.zero_grad();
    loss_of(theirs, step).backward();
    ref.step();
  }
}

TEST(Adam, MatchesLibTorchAdamWithL2) {
  torch::manual_seed(1);
  torch::Tensor ours = torch::randn({5, 3}).requires_grad_(true);
  torch::Tensor theirs = ours.detach().clone().requires_grad_(true);
  auto opt = create_optimizer(
      cfg("type: adam\nlr: 0.05\nbetas: [0.9, 0.99]\nepsilon: 1.0e-8\nweight_decay: 0.01\n"),
      {ParamGroup{"network", {ours}, false}});
  torch::optim::Adam ref({theirs}, torch::optim::AdamOptions(0.05).betas({0.9, 0.99}).eps(1e-8).weight_decay(0.01));
  run_side_by_side(*opt, ours, ref, theirs, 25);
  EXPECT_TRUE(torch::allclose(ours, theirs, 1e-5, 1e-6)) << ours - theirs;
  EXPECT_EQ(opt->steps(), 25);
}

TEST(Sgd, MatchesLibTorchSgdWithMomentum) {
  torch::manual_seed(2);
  torch::Tensor ours = torch::randn({7}).requires_grad_(true);
  torch::Tensor theirs = ours.detach().clone().requires_grad_(true);
  auto opt = create_optimizer(cfg("type: sgd\nlr: 0.01\nmomentum: 0.9\nweight_decay: 0.1\n"),
                              {ParamGroup{"network", {ours}, false}});
  torch::optim::SGD ref({theirs}, torch::optim::SGDOptions(0.01).momentum(0.9).weight_decay(0.1));
  run_side_by_side(*opt, ours, ref, theirs, 10);
  EXPECT_TRUE(torch::allclose(ours, theirs, 1e-5, 1e-6));
}

TEST(Adam, GridRowsWithoutGradientStayPut) {
  // A [rows, 2] "table": each step touches rows 0 and 3 only.
  torch::manual_seed(3);
  torch::Tensor table = torch::randn({6, 2}).requires_grad_(true);
  torch::Tensor before = table.detach().clone();
  torch::Tensor dense = table.detach().clone().requires_grad_(true);
  auto opt = create_optimizer(cfg("lr: 0.1\nweight_decay: 0.5\n"), {ParamGroup{"grid", {table}, true}});
  auto dense_opt = create_optimizer(cfg("lr: 0.1\nsparse_grid: false\n"),
                                    {ParamGroup{"grid", {dense}, true}});
  torch::Tensor rows = torch::tensor({0, 3});
  for (int step = 0; step < 5; ++step) {
    for (auto* p : {&table, &dense}) {
      (p == &table ? opt : dense_opt)->zero_grad();
      p->index_select(0, rows).pow(2).sum().backward();
    }
    opt->step(1.0);
    dense_opt->step(1.0);
  }
  for (int r : {1, 2, 4, 5}) EXPECT_TRUE(torch::equal(table[r], before[r])) << "row " << r << " moved";
  for (int r : {0, 3}) {
    EXPECT_FALSE(torch::equal(table[r], before[r]));
    // Grids get no L2 by default (weight_decay applies to non-grid groups), so the touched rows
    // follow the dense update exactly.
    EXPECT_TRUE(torch::allclose(table[r], dense[r], 0, 0)) << table[r] << dense[r];
  }
}

TEST(Adam, RowLazyUpdatesOfLargeTablesMatchTheDenseUpdateOnTouchedRows) {
  // Tables that span many of the kernel's chunks (1024 elements) and vectors (16 lanes): rows of
  // 1, 2, 4, 8 and 16 elements (the vector path, with tails of fewer than 16 elements), 3 and
  // 1500 (the generic loop); touched rows at random, a run of rows all touched, a run
  // untouched, and touched rows whose gradient is nonzero in their first element only (the
  // whole row is updated, as the dense update does).
  for (auto [rows, width] : {std::pair{3000, 2}, std::pair{3001, 2}, std::pair{1237, 1}, std::pair{517, 4},
                             std::pair{259, 8}, std::pair{131, 16}, std::pair{700, 3}, std::pair{12, 1500}}) {
    torch::manual_seed(rows);
    torch::Tensor touched = torch::rand({rows}) < 0.5;
    touched.narrow(0, 0, rows / 4).fill_(true);
    touched.narrow(0, rows / 4, rows / 4).fill_(false);
    torch::Tensor mask = touched.to(torch::kFloat32).unsqueeze(1).repeat({1, width});
    if (width > 1) mask.narrow(1, 1, width - 1).mul_((torch::rand({rows, 1}) < 0.5).to(torch::kFloat32));
    torch::Tensor table = torch::randn({rows, width}).requires_grad_(true);
    torch::Tensor dense = table.detach().clone().requires_grad_(true);
    const torch::Tensor before = table.detach().clone();
    auto opt = create_optimizer(cfg("lr: 0.1\n"), {ParamGroup{"grid", {table}, true}});
    auto dense_opt = create_optimizer(cfg("lr: 0.1\nsparse_grid: false\n"), {ParamGroup{"grid", {dense}, true}});
    for (int step = 0; step < 3; ++step) {
      for (auto* p : {&table, &dense}) {
        (p == &table ? opt : dense_opt)->zero_grad();
        (p->pow(2) * mask).sum().backward();
      }
      opt->step(1.0);
      dense_opt->step(1.0);
    }
    const torch::Tensor t = table.detach(), d = dense.detach();
    EXPECT_TRUE(torch::equal(t.index({touched}), d.index({touched}))) << rows << " x " << width;
    EXPECT_TRUE(torch::equal(t.index({~touched}), before.index({~touched}))) << rows << " x " << width;
    EXPECT_FALSE(torch::equal(t.index({touched}), before.index({touched})));
  }
}

TEST(Adam, SparseRowsKeepTheirMoments) {
  // A row touched once and then left alone must not keep drifting on its momentum.
  torch::Tensor table = torch::zeros({4, 2}).requires_grad_(true);
  auto opt = create_optimizer(cfg("lr: 0.1\n"), {ParamGroup{"grid", {table}, true}});
  opt->zero_grad();
  (table[1].sum() * 3).backward();
  opt->step(1.0);
  torch::Tensor after_first = table.detach().clone();
  for (int i = 0; i < 3; ++i) {
    opt->zero_grad();
    (table[2].sum()).backward();
    opt->step(1.0);
  }
  EXPECT_TRUE(torch::equal(table[1], after_first[1]));
  EXPECT_FALSE(torch::equal(table[2], after_first[2]));
}

TEST(Optimizer, PerGroupSettings) {
  torch::Tensor a = torch::ones({3}).requires_grad_(true), b = torch::ones({3}).requires_grad_(true);
  auto opt = create_optimizer(cfg("type: sgd\nlr: 0.1\ngroups: {grid: {lr: 0.5}}\n"),
                              {ParamGroup{"grid", {a}, true}, ParamGroup{"network", {b}, false}});
  EXPECT_DOUBLE_EQ(opt->settings()[0].lr, 0.5);
  EXPECT_DOUBLE_EQ(opt->settings()[1].lr, 0.1);
  EXPECT_TRUE(opt->settings()[0].sparse);
  EXPECT_FALSE(opt->settings()[1].sparse);
  opt->zero_grad();
  (a.sum() + b.sum()).backward();
  opt->step(0.5);  // the schedule's factor scales every group
  EXPECT_NEAR(a[0].item<float>(), 1 - 0.25, 1e-7);
  EXPECT_NEAR(b[0].item<float>(), 1 - 0.05, 1e-7);
}

TEST(Optimizer, ConfigErrors) {
  torch::Tensor a = torch::ones({3}).requires_grad_(true);
  auto make = [&](const std::string& y) {
    return create_optimizer(cfg(y), {ParamGroup{"network", {a}, false}});
  };
  EXPECT_THROW(make("type: adamw\n"), ConfigError);
  EXPECT_THROW(make("lr: -1\n"), ConfigError);
  EXPECT_THROW(make("betas: [0.9, 1.0]\n"), ConfigError);
  try {
    make("groups: {gird: {lr: 0.1}}\n");
    FAIL() << "an unknown group must be an error";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("no parameter group 'gird'"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("<test>:1"), std::string::npos) << e.what();
  }
}

TEST(Optimizer, StateRoundTrip) {
  torch::Tensor a = torch::randn({4}).requires_grad_(true);
  auto opt = create_optimizer(cfg("lr: 0.1\n"), {ParamGroup{"network", {a}, false}});
  opt->zero_grad();
  a.pow(2).sum().backward();
  opt->step(1);
  auto state = opt->state();
  torch::Tensor b = a.detach().clone().requires_grad_(true);
  auto restored = create_optimizer(cfg("lr: 0.1\n"), {ParamGroup{"network", {b}, false}});
  restored->load_state(state, "<state>");
  EXPECT_EQ(restored->steps(), 1);
  for (auto* o : {opt.get(), restored.get()}) {
    o->zero_grad();
  }
  a.pow(2).sum().backward();
  b.pow(2).sum().backward();
  opt->step(1);
  restored->step(1);
  EXPECT_TRUE(torch::equal(a, b));
  state.pop_back();
  EXPECT_THROW(restored->load_state(state, "<state>"), InputError);
}

TEST(Optimizer, DetectsNonFiniteGradients) {
  torch::Tensor a = torch::ones({100000}).requires_grad_(true);
  std::vector<ParamGroup> g{ParamGroup{"network", {a}, false}};
  EXPECT_TRUE(gradients_finite(g));  // no gradient yet
  a.sum().backward();
  EXPECT_TRUE(gradients_finite(g));
  a.mutable_grad()[77777] = std::numeric_limits<float>::quiet_NaN();
  EXPECT_FALSE(gradients_finite(g));
  a.mutable_grad()[77777] = -std::numeric_limits<float>::infinity();
  EXPECT_FALSE(gradients_finite(g));
  a.mutable_grad()[77777] = std::numeric_limits<float>::infinity();
  EXPECT_FALSE(gradients_finite(g));
  a.mutable_grad()[77777] = -std::numeric_limits<float>::quiet_NaN();
  EXPECT_FALSE(gradients_finite(g));
  for (float finite : {3.4e38f, -3.4e38f, 1e-42f, -0.f}) {  // largest, subnormal, negative zero
    a.mutable_grad()[77777] = finite;
    EXPECT_TRUE(gradients_finite(g)) << finite;
  }
  a.mutable_grad()[99999] = std::numeric_limits<float>::quiet_NaN();  // the last element
  EXPECT_FALSE(gradients_finite(g));
}

TEST(LrSchedule, Factors) {
  auto s = LrSchedule::from_config(cfg("type: exponential\ngamma: 0.5\ndecay_interval: 10\n"), 100);
  EXPECT_DOUBLE_EQ(s.factor(0), 1.0);
  EXPECT_DOUBLE_EQ(s.factor(20), 0.25);
  EXPECT_NEAR(s.factor(5), std::sqrt(0.5), 1e-12);
  s = LrSchedule::from_config(cfg("type: step\ngamma: 0.1\ndecay_interval: 10\ndecay_start: 5\n"), 100);
  EXPECT_DOUBLE_EQ(s.factor(14), 1.0);
  EXPECT_NEAR(s.factor(15), 0.1, 1e-15);
  EXPECT_NEAR(s.factor(34), 0.01, 1e-15);
  s = LrSchedule::from_config(cfg("type: cosine\nmin_factor: 0.1\n"), 100);
  EXPECT_DOUBLE_EQ(s.factor(0), 1.0);
  EXPECT_NEAR(s.factor(50), 0.5, 1e-12);
  EXPECT_DOUBLE_EQ(s.factor(100), 0.1);
  s = LrSchedule::from_config(cfg("warmup_steps: 4\nwarmup_start: 0.2\n"), 100);
  EXPECT_DOUBLE_EQ(s.factor(0), 0.2);
  EXPECT_DOUBLE_EQ(s.factor(2), 0.6);
  EXPECT_DOUBLE_EQ(s.factor(4), 1.0);
  EXPECT_THROW(LrSchedule::from_config(cfg("type: linear\n"), 100), ConfigError);
  EXPECT_THROW(LrSchedule::from_config(cfg("type: step\ngamma: 2\n"), 100), ConfigError);
}

TEST(Ema, AveragesAndSwaps) {
  torch::Tensor p = torch::zeros({2});
  Ema ema({p}, 0.5);
  p.fill_(4);
  ema.update();  // 0.5 * 0 + 0.5 * 4
  EXPECT_FLOAT_EQ(ema.shadows()[0][0].item<float>(), 2.f);
  {
    EmaScope scope(&ema);
    EXPECT_FLOAT_EQ(p[0].item<float>(), 2.f);
  }
  EXPECT_FLOAT_EQ(p[0].item<float>(), 4.f);
  Ema off({p}, 0.0);
  EXPECT_FALSE(off.enabled());
  EmaScope noop(&off);
  EXPECT_FLOAT_EQ(p[0].item<float>(), 4.f);
}

}  // namespace
}  // namespace nrlab::neural
