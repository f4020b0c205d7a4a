// Losses: every registered type on ordinary, all-zero, huge (1e30) and firefly (one 1e6 pixel)
// inputs, with gradients against finite differences or the closed form; SSIM against core's.
// nrlab-test-labels: unit
#include "core/base/error.h"
#include "core/image/metrics.h"
#include "neural/interop.h"
#include "neural/loss/loss.h"
#include "neural/loss/ssim.h"
#include "tests/neural/gradcheck.h"
#include "tests/testing/testing.h"

namespace nrlab {
namespace {

using neural::create_loss;
using neural::LossPtr;

LossPtr make(const std::string& yaml) {
  Config cfg = Config::parse(yaml, "<test>", "loss");
  LossPtr loss = create_loss(cfg);
  cfg.check_unused();
  return loss;
}

/// Per-element gradient each loss should have, in double, for prediction p and target t with
/// n elements (nullopt: check against finite differences instead).
using ExpectedGradient =
    std::function<torch::Tensor(const torch::Tensor& p, const torch::Tensor& t)>;

struct LossCase {
  std::string type;
  std::string yaml;
  ExpectedGradient gradient;  ///< closed form; empty: finite differences only
};

torch::Tensor relative_gradient(const torch::Tensor& p, const torch::Tensor& t) {
  return 2 * (p - t) / (p * p + 0.01) / static_cast<double>(p.numel());
}

torch::Tensor luminance_gradient(const torch::Tensor& p, const torch::Tensor& t) {
  torch::Tensor lum = 0.299 * p.select(-1, 0) + 0.587 * p.select(-1, 1) + 0.114 * p.select(-1, 2);
  return 2 * (p - t) / (lum * lum + 0.01).unsqueeze(-1) / static_cast<double>(p.numel());
}

const std::vector<LossCase>& loss_cases() {
  static const std::vector<LossCase> cases = {
      {"l2", "{type: l2}",
       [](const torch::Tensor& p, const torch::Tensor& t) {
         return 2 * (p - t) / double(p.numel());
       }},
      {"l1", "{type: l1}",
       [](const torch::Tensor& p, const torch::Tensor& t) {
         return (p - t).sign() / double(p.numel());
       }},
      {"huber", "{type: huber, delta: 0.5}",
       [](const torch::Tensor& p, const torch::Tensor& t) {
         torch::Tensor d = p - t;
         return torch::where(d.abs() <= 0.5, d, 0.5 * d.sign()) / double(p.numel());
       }},
      {"relative_l2", "{type: relative_l2, epsilon: 0.01}", relative_gradient},
      {"relative_l2_luminance", "{type: relative_l2_luminance, epsilon: 0.01}", luminance_gradient},
      {"ssim", "{type: ssim, window: 11, sigma: 1.5, k1: 0.01, k2: 0.03, dynamic_range: 1}", {}},
      {"sum", "{type: sum, terms: [{type: l1, weight: 0.8}, {type: l2, weight: 0.2}]}",
       [](const torch::Tensor& p, const torch::Tensor& t) {
         return (0.8 * (p - t).sign() + 0.2 * 2 * (p - t)) / double(p.numel());
       }},
  };
  return cases;
}

/// Prediction/target pairs of a 12x12 RGB image (every loss accepts images).
struct Inputs {
  std::string name;
  torch::Tensor prediction, target;
};

std::vector<Inputs> input_sets() {
  torch::manual_seed(21);
  torch::Tensor p = torch::rand({12, 12, 3}), t = torch::rand({12, 12, 3});
  torch::Tensor firefly = t.clone();
  firefly[5][7][0] = 1e6f;
  return {{"ordinary", p, t},
          {"zero target", p, torch::zeros_like(t)},
          {"all zero", torch::zeros_like(p), torch::zeros_like(t)},
          {"huge (1e30)", p * 1e30f, t},
          {"huge target (1e30)", p, t * 1e30f},
          {"firefly (1e6)", firefly, t}};
}

TEST(Losses, EveryRegisteredTypeHasATestCase) {
  for (const auto& name : neural::losses().names()) {
    bool found = false;
    for (const auto& c : loss_cases()) found |= c.type == name;
    EXPECT_TRUE(found) << "loss '" << name << "' is registered but has no row in loss_cases()";
  }
}

TEST(Losses, FiniteWithTheExpectedGradientsOnHardInputs) {
  for (const auto& c : loss_cases()) {
    if (!neural::losses().contains(c.type)) continue;
    LossPtr loss = make(c.yaml);
    EXPECT_EQ(loss->to_string().rfind(c.type, 0), 0u) << loss->to_string();
    for (const auto& in : input_sets()) {
      SCOPED_TRACE(c.type + ", " + in.name);
      torch::Tensor p = in.prediction.clone().requires_grad_(true);
      torch::Tensor value = loss->forward(p, in.target);
      EXPECT_EQ(value.dim(), 0);
      EXPECT_EQ(value.scalar_type(), torch::kFloat32);
      // An error of 1e30 squared is not a float32: l2's value overflows, and so does the
      // relative losses' when the target is huge (their denominator is the prediction's).
      // The gradients never do.
      // (The sum case has an l2 term.)
      const bool overflow = ((c.type == "l2" || c.type == "sum") && in.name.find("huge") == 0) ||
                            (c.type.rfind("relative", 0) == 0 && in.name == "huge target (1e30)");
      EXPECT_EQ(std::isfinite(value.item<float>()), !overflow) << value.item<float>();
      EXPECT_GE(value.item<float>(), 0.0f);
      value.backward();
      torch::Tensor g = p.grad();
      ASSERT_TRUE(g.defined());
      EXPECT_TRUE(torch::isfinite(g).all().item<bool>());
      if (c.gradient) {
        // The closed form (relative losses: the denominator is a constant).
        torch::Tensor expected =
            c.gradient(in.prediction.to(torch::kFloat64), in.target.to(torch::kFloat64));
        testing::expect_gradients_match(g, expected, 1e-5, 1e-30, c.type + " closed form");
      }
    }
  }
}

TEST(Losses, GradientsMatchFiniteDifferences) {
  torch::manual_seed(5);
  torch::Tensor p = torch::rand({12, 12, 3}, torch::kFloat64) + 0.1;
  torch::Tensor t = torch::rand({12, 12, 3}, torch::kFloat64);
  for (const auto& c : loss_cases()) {
    if (!neural::losses().contains(c.type)) continue;
    // The relative losses detach their denominator: finite differences would see it move.
    if (c.type.rfind("relative", 0) == 0) continue;
    LossPtr loss = make(c.yaml);
    auto f = [&](const torch::Tensor& x) { return loss->forward(x, t); };
    torch::Tensor w = torch::ones({}, torch::kFloat64);
    // A step of 1e-5 keeps the rounding noise of the differences (~1e-16 / h) far below the
    // per-element gradients (~1e-6 for ssim, a mean over 432 elements).
    testing::expect_gradients_match(testing::autograd_gradient(f, p, w),
                                    testing::numeric_gradient(f, p, w, 1e-5), 1e-5, 1e-10, c.type);
  }
}

TEST(Losses, IdenticalInputsGiveZero) {
  torch::manual_seed(6);
  torch::Tensor p = torch::rand({2, 16, 16, 3});
  for (const auto& c : loss_cases()) {
    if (!neural::losses().contains(c.type)) continue;
    EXPECT_NEAR(make(c.yaml)->forward(p, p.clone()).item<float>(), 0.0f, 1e-7f) << c.type;
  }
}

TEST(Losses, RelativeL2ByHand) {
  torch::Tensor p = torch::tensor({{0.5f, 2.0f, 0.0f}});
  torch::Tensor t = torch::tensor({{1.0f, 1.0f, 1.0f}});
  const double expected = (0.25 / 0.26 + 1.0 / 4.01 + 1.0 / 0.01) / 3;
  EXPECT_NEAR(make("{type: relative_l2}")->forward(p, t).item<float>(), expected, 1e-5);
  // Luminance 0.299 * 0.5 + 0.587 * 2 = 1.3235 for every channel of the pixel.
  const double lum = 0.299 * 0.5 + 0.587 * 2.0;
  const double expected_lum = (0.25 + 1.0 + 1.0) / (lum * lum + 0.01) / 3;
  EXPECT_NEAR(make("{type: relative_l2_luminance}")->forward(p, t).item<float>(), expected_lum,
              1e-5);
  // With six channels the two RGB triples add up (tcnn).
  torch::Tensor p6 = torch::tensor({{0.5f, 2.0f, 0.0f, 0.5f, 0.0f, 1.0f}});
  torch::Tensor t6 = torch::zeros({1, 6});
  const double lum6 = 0.299 * 1.0 + 0.587 * 2.0 + 0.114 * 1.0;
  EXPECT_NEAR(make("{type: relative_l2_luminance}")->forward(p6, t6).item<float>(),
              (0.25 + 4 + 0 + 0.25 + 0 + 1) / (lum6 * lum6 + 0.01) / 6, 1e-5);
  EXPECT_THROW(
      make("{type: relative_l2_luminance}")->forward(torch::zeros({4, 2}), torch::zeros({4, 2})),
      InternalError);
}

TEST(Losses, HuberAndL1ByHand) {
  torch::Tensor p = torch::tensor({0.2f, 3.0f}), t = torch::zeros({2});
  EXPECT_NEAR(make("{type: huber, delta: 1}")->forward(p, t).item<float>(), (0.02 + 2.5) / 2, 1e-6);
  EXPECT_NEAR(make("{type: l1}")->forward(p, t).item<float>(), 1.6, 1e-6);
  EXPECT_NEAR(make("{type: l2}")->forward(p, t).item<float>(), (0.04 + 9) / 2, 1e-5);
}

TEST(Ssim, MatchesTheCoreMetric) {
  torch::manual_seed(8);
  for (int channels : {1, 3}) {
    torch::Tensor a = torch::rand({32, 32, channels});
    torch::Tensor b = (a + 0.2 * torch::randn({32, 32, channels})).clamp(0, 1);
    const double reference = ssim(neural::tensor_to_image(a), neural::tensor_to_image(b));
    EXPECT_NEAR(neural::ssim(a, b).item<double>(), reference, 1e-4) << channels;
    // Tighter than required: both evaluate in double.
    EXPECT_NEAR(neural::ssim(a, b).item<double>(), reference, 1e-10) << channels;
    EXPECT_NEAR(make("{type: ssim}")->forward(b, a).item<float>(), 1 - reference, 1e-6);
  }
  // Non-default options are passed through.
  SsimOptions o;
  o.window = 7;
  o.sigma = 1.0;
  torch::Tensor a = torch::rand({20, 24, 2}), b = torch::rand({20, 24, 2});
  EXPECT_NEAR(neural::ssim(a, b, o).item<double>(),
              ssim(neural::tensor_to_image(a), neural::tensor_to_image(b), o), 1e-10);
}

TEST(Ssim, BatchIsTheMeanOfItsImages) {
  torch::manual_seed(9);
  torch::Tensor a = torch::rand({2, 16, 16, 3}), b = torch::rand({2, 16, 16, 3});
  const double mean =
      0.5 * (neural::ssim(a[0], b[0]).item<double>() + neural::ssim(a[1], b[1]).item<double>());
  EXPECT_NEAR(neural::ssim(a, b).item<double>(), mean, 1e-12);
  EXPECT_NEAR(neural::ssim(a, a).item<double>(), 1.0, 1e-12);
}

TEST(Ssim, ShapeChecks) {
  LossPtr loss = make("{type: ssim}");
  EXPECT_THROW(loss->forward(torch::zeros({10, 10, 3}), torch::zeros({10, 10, 3})), InternalError);
  EXPECT_THROW(loss->forward(torch::zeros({100, 3}), torch::zeros({100, 3})), InternalError);
  EXPECT_THROW(loss->forward(torch::zeros({12, 12, 3}), torch::zeros({12, 12, 1})), InternalError);
  EXPECT_NE(loss->input_shape().find("[B?, H, W, C]"), std::string::npos);
}

TEST(EikonalLoss, ValuesAndGradients) {
  torch::Tensor unit = torch::tensor({{1.0, 0.0, 0.0}, {0.0, 0.6, 0.8}});
  EXPECT_NEAR(neural::eikonal_loss(unit).item<float>(), 0.0f, 1e-7f);
  torch::Tensor g = torch::tensor({{3.0, 0.0, 4.0}, {0.0, 0.0, 0.0}}).requires_grad_(true);
  torch::Tensor value = neural::eikonal_loss(g);
  EXPECT_NEAR(value.item<float>(), (16.0 + 1.0) / 2, 1e-5);
  value.backward();
  EXPECT_TRUE(torch::isfinite(g.grad()).all().item<bool>());  // |g| = 0 has no NaN
  torch::manual_seed(3);
  torch::Tensor x = torch::randn({5, 3}, torch::kFloat64);
  auto f = [](const torch::Tensor& t) { return neural::eikonal_loss(t); };
  torch::Tensor w = torch::ones({}, torch::kFloat64);
  testing::expect_gradients_match(testing::autograd_gradient(f, x, w),
                                  testing::numeric_gradient(f, x, w, 1e-6), 1e-6, 1e-10, "eikonal");
  EXPECT_THROW(neural::eikonal_loss(torch::zeros({4, 2})), InternalError);
}

TEST(Losses, ConfigErrors) {
  NR_EXPECT_THROW_MSG(make("{type: l3}"), ConfigError, "unknown loss 'l3'");
  NR_EXPECT_THROW_MSG(make("{type: huber, delta: 0}"), ConfigError,
                      "<test>:1:22: key 'delta': must be positive and finite, got 0");
  NR_EXPECT_THROW_MSG(make("{type: relative_l2, epsilon: -1}"), ConfigError, "key 'epsilon'");
  NR_EXPECT_THROW_MSG(make("{type: relative_l2_luminance, epsilon: inf}"), ConfigError,
                      "key 'epsilon'");
  NR_EXPECT_THROW_MSG(make("{type: ssim, window: 0}"), ConfigError, "key 'window'");
  NR_EXPECT_THROW_MSG(make("{type: ssim, sigma: -1}"), ConfigError, "key 'sigma'");
  NR_EXPECT_THROW_MSG(make("{type: l2, delta: 1}"), ConfigError, "delta");
  EXPECT_THROW(make("{type: l2}")->forward(torch::zeros({3}), torch::zeros({4})), InternalError);
}

}  // namespace
}  // namespace nrlab
