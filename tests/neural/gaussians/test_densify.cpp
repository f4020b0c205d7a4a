// Densification on a constructed case: which Gaussians are cloned, split and pruned, where the
// split children land, the opacity reset, the schedule, and the optimizer moments: kept
// Gaussians keep theirs, new ones start at zero.
#include <cmath>

#include "neural/gaussians/densify.h"
#include "neural/optim/optimizer.h"
#include "tests/testing/testing.h"

namespace nrlab::neural {
namespace {

/// Six Gaussians: 0-2 small (max scale 0.001), 3-5 large (0.5); 2 nearly transparent.
std::shared_ptr<GaussianModel> six_gaussians() {
  InitialPoints p{torch::tensor({0., 0., 0., 1., 0., 0., 2., 0., 0., 0., 1., 0., 0., 2., 0., 0., 0., 3.},
                                torch::kFloat32)
                      .view({6, 3}),
                  torch::full({6, 3}, 0.5f)};
  auto m = std::make_shared<GaussianModel>(p, 0.5);
  torch::NoGradGuard no_grad;
  m->log_scales().slice(0, 0, 3).fill_(std::log(0.001));
  m->log_scales().slice(0, 3, 6).fill_(std::log(0.5));
  m->log_scales()[4][1] = std::log(0.05);  // anisotropic: max scale still 0.5
  m->opacity_logits()[2] = -8.0f;          // sigmoid(-8) = 0.0003 < 0.005
  return m;
}

/// Statistics that make Gaussians 0 and 3 grow: their mean NDC gradient is 1e-3 (> 2e-4).
void accumulate_growth(DensifyStrategy& s) {
  const int w = 100, h = 80;
  torch::Tensor radii = torch::tensor({3, 3, 3, 3, 3, 3}, torch::kInt32);
  torch::Tensor grad = torch::zeros({6, 2});
  grad[0][0] = 1e-3f / (0.5f * w);  // NDC x gradient 1e-3
  grad[3][1] = 1e-3f / (0.5f * h);
  grad[1][0] = 1e-5f / (0.5f * w);  // below the threshold
  s.accumulate(radii, grad, w, h);
  radii[5] = 0;  // not seen: its statistics do not change
  s.accumulate(radii, grad, w, h);
}

TEST(Densify, ClonesSmallSplitsLargeAndPrunesTransparentGaussians) {
  auto model = six_gaussians();
  DensifyStrategy strategy(DensifyOptions{}, 1.0, 6);
  accumulate_growth(strategy);
  const torch::Tensor old_means = model->means().detach().clone();
  const torch::Tensor old_scales = model->log_scales().detach().clone();
  const std::vector<RowChange> changes = strategy.grow_and_prune(*model, false, 7);
  const DensifyCounts& c = strategy.last();
  EXPECT_EQ(c.cloned, 1);
  EXPECT_EQ(c.split, 1);
  EXPECT_EQ(c.pruned, 1);  // Gaussian 2
  // Kept 0, 1, 4, 5 (2 pruned, 3 replaced by its children), a clone of 0, two children of 3.
  ASSERT_EQ(model->count(), 7);
  ASSERT_EQ(changes.size(), 6u);
  const std::vector<int64_t> expected = {0, 1, 4, 5, -1, -1, -1};
  for (const RowChange& change : changes) EXPECT_EQ(change.source, expected);
  // The clone is a copy; the children are drawn around their parent with scales / 1.6.
  EXPECT_TRUE(torch::equal(model->means()[4], old_means[0]));
  for (int k : {5, 6}) {
    EXPECT_TRUE(torch::allclose(model->log_scales()[k], old_scales[3] - std::log(1.6), 1e-6, 1e-6));
    const double d = (model->means()[k] - old_means[3]).norm().item<double>();
    EXPECT_GT(d, 0);
    EXPECT_LT(d, 5 * 0.5 * std::sqrt(3.0));  // within 5 sigma of the parent
  }
  // Every parameter has the new row count; statistics restart.
  for (const torch::Tensor& p : model->all_parameters()) EXPECT_EQ(p.size(0), 7);
  ASSERT_EQ(strategy.state().size(), 2u);
  EXPECT_EQ(strategy.state()[0].second.size(0), 7);
  EXPECT_EQ(strategy.state()[1].second.sum().item<int64_t>(), 0);
}

TEST(Densify, PrunesLargeGaussiansOnlyAfterTheFirstReset) {
  auto model = six_gaussians();
  DensifyStrategy strategy(DensifyOptions{}, 1.0, 6);
  strategy.accumulate(torch::zeros({6}, torch::kInt32), torch::zeros({6, 2}), 10, 10);
  strategy.grow_and_prune(*model, true, 1);
  // No growth; 2 (transparent) and 3, 4, 5 (max scale 0.5 > 0.1 x scene scale) removed.
  EXPECT_EQ(strategy.last().pruned, 4);
  EXPECT_EQ(model->count(), 2);
}

TEST(Densify, TheCapGrowsOnlyTheSteepestCandidates) {
  auto model = six_gaussians();
  DensifyOptions o;
  o.max_count = 7;  // room for one more Gaussian
  DensifyStrategy strategy(o, 1.0, 6);
  torch::Tensor grad = torch::zeros({6, 2});
  grad[0][0] = 1e-3f / 5;  // NDC 1e-3
  grad[3][0] = 2e-3f / 5;  // NDC 2e-3: the steeper one
  strategy.accumulate(torch::full({6}, 2, torch::kInt32), grad, 10, 10);
  strategy.grow_and_prune(*model, false, 1);
  EXPECT_EQ(strategy.last().cloned, 0);
  EXPECT_EQ(strategy.last().split, 1);
}

TEST(Densify, KeptGaussiansKeepTheirOptimizerMomentsAndNewOnesStartAtZero) {
  auto model = six_gaussians();
  auto groups = model->parameter_groups(1.0);
  auto optimizer = create_optimizer(Config::parse("type: adam\nlr: 0.01\n", "<test>", "optimizer"), groups);
  for (const torch::Tensor& p : model->all_parameters()) p.mutable_grad() = torch::randn_like(p);
  optimizer->step(1.0);
  auto moments = [&](const std::string& name) {
    for (const auto& [k, v] : optimizer->state())
      if (k == name) return v.clone();
    ADD_FAILURE() << "no state " << name;
    return torch::Tensor();
  };
  const torch::Tensor m_before = moments("adam_m.means.0"), v_before = moments("adam_v.opacities.0");
  DensifyStrategy strategy(DensifyOptions{}, 1.0, 6);
  accumulate_growth(strategy);
  for (const RowChange& c : strategy.grow_and_prune(*model, false, 3)) optimizer->remap_rows(c.param, c.source);
  const torch::Tensor m_after = moments("adam_m.means.0"), v_after = moments("adam_v.opacities.0");
  ASSERT_EQ(m_after.size(0), 7);
  const std::vector<int64_t> kept = {0, 1, 4, 5};
  for (size_t i = 0; i < kept.size(); ++i) {
    EXPECT_TRUE(torch::equal(m_after[static_cast<int64_t>(i)], m_before[kept[i]]));
    EXPECT_TRUE(torch::equal(v_after[static_cast<int64_t>(i)], v_before[kept[i]]));
  }
  EXPECT_EQ(m_after.slice(0, 4).abs().sum().item<float>(), 0.f);
  EXPECT_EQ(v_after.slice(0, 4).abs().sum().item<float>(), 0.f);
  // The reset clamps opacities to 0.01 and restarts their moments only.
  for (const RowChange& c : strategy.reset_opacities(*model)) optimizer->remap_rows(c.param, c.source);
  EXPECT_LE(torch::sigmoid(model->opacity_logits()).max().item<float>(), 0.01f + 1e-6f);
  EXPECT_EQ(moments("adam_v.opacities.0").abs().sum().item<float>(), 0.f);
  EXPECT_TRUE(torch::equal(moments("adam_m.means.0"), m_after));
}

TEST(Densify, FollowsTheSchedule) {
  DensifyOptions o;
  o.start = 100;
  o.stop = 400;
  o.every = 100;
  o.reset_every = 300;
  auto model = six_gaussians();
  DensifyStrategy strategy(o, 1.0, 6);
  auto changed = [&](int64_t step) {
    strategy.accumulate(torch::zeros({model->count()}, torch::kInt32), torch::zeros({model->count(), 2}), 10, 10);
    return strategy.step(step, *model, 1).size();
  };
  EXPECT_EQ(changed(50), 0u);
  EXPECT_EQ(changed(100), 0u);  // densification starts after `start`
  EXPECT_EQ(changed(150), 0u);
  EXPECT_EQ(changed(200), 6u);  // every parameter
  EXPECT_EQ(changed(300), 7u);  // and the opacity reset
  EXPECT_EQ(changed(400), 0u);  // stopped
}

TEST(Densify, NeighbourDistancesMatchBruteForce) {
  torch::manual_seed(4);
  const torch::Tensor p = torch::rand({500, 3}) * torch::tensor({4.f, 1.f, 0.01f});  // flat cloud
  const torch::Tensor fast = mean_neighbour_distance(p, 3);
  // Pairwise distances directly (cdist's matrix-product form loses the small ones).
  const torch::Tensor pd = p.to(torch::kFloat64);
  const torch::Tensor d = (pd.unsqueeze(1) - pd.unsqueeze(0)).norm(2, 2) + torch::eye(500, torch::kFloat64) * 1e9;
  const torch::Tensor slow = std::get<0>(d.topk(3, 1, false)).mean(1).to(torch::kFloat32);
  EXPECT_TRUE(torch::allclose(fast, slow, 1e-4, 1e-6)) << (fast - slow).abs().max().item<float>();
  EXPECT_EQ(mean_neighbour_distance(torch::zeros({1, 3})).item<float>(), 0.f);
}

}  // namespace
}  // namespace nrlab::neural
