// The fused CPU MLP against LibTorch's layers (float64 and float32), finite differences, tile
// borders and odd batch sizes, thread counts, NaN and second derivatives.
// nrlab-test-labels: unit
#include "core/base/error.h"
#include "core/base/parallel.h"
#include "neural/network/fused_mlp.h"
#include "neural/network/mlp.h"
#include "tests/neural/gradcheck.h"
#include "tests/testing/testing.h"

namespace nrlab {
namespace {

using neural::Mlp;
using neural::MlpConfig;

/// A fused MLP and a LibTorch one with the same weights, in `dtype`.
struct Pair {
  std::shared_ptr<Mlp> fused, reference;
};

Pair make_pair(int in, int out, MlpConfig c, torch::Dtype dtype, uint64_t seed = 1) {
  torch::manual_seed(seed);
  c.implementation = "fused";
  auto fused = std::make_shared<Mlp>(in, out, c);
  c.implementation = "torch";
  auto reference = std::make_shared<Mlp>(in, out, c);
  fused->to(torch::kFloat64);
  reference->to(torch::kFloat64);
  {
    torch::NoGradGuard no_grad;
    auto pf = fused->parameters(), pr = reference->parameters();
    for (size_t i = 0; i < pf.size(); ++i) {
      // Biases are nonzero (the default init's are) and weights large enough that hidden
      // units are on both sides of every activation's kink.
      pf[i].copy_(torch::randn_like(pf[i]) * 0.5);
      pr[i].copy_(pf[i]);
    }
  }
  // The same values for every dtype (drawn in float64, then rounded).
  fused->to(dtype);
  reference->to(dtype);
  EXPECT_TRUE(fused->fused());
  EXPECT_FALSE(reference->fused());
  return {fused, reference};
}

/// Output, input gradient and parameter gradients of sum(mlp(x) * w).
struct Result {
  torch::Tensor y, dx;
  std::vector<torch::Tensor> grads;
};

Result run(Mlp& mlp, const torch::Tensor& x_in, const torch::Tensor& w, bool want_dx = true) {
  mlp.zero_grad();
  torch::Tensor x = x_in.detach().clone().requires_grad_(want_dx);
  torch::Tensor y = mlp.forward(x);
  (y * w).sum().backward();
  Result r{y.detach(), want_dx ? x.grad().detach() : torch::Tensor(), {}};
  for (const auto& p : mlp.parameters()) r.grads.push_back(p.grad().detach().clone());
  return r;
}

/// max |a - b| / (atol + rtol * max |b|) over the tensors: <= 1 passes.
void expect_close(const torch::Tensor& a, const torch::Tensor& b, double rtol, const std::string& what) {
  ASSERT_EQ(a.sizes(), b.sizes()) << what;
  const double scale = b.abs().max().item<double>();
  const double err = (a.to(torch::kFloat64) - b.to(torch::kFloat64)).abs().max().item<double>();
  EXPECT_LE(err, rtol * std::max(scale, 1e-30)) << what << ": max error " << err << ", scale " << scale;
}

void expect_results_close(const Result& f, const Result& r, double rtol, const std::string& what) {
  expect_close(f.y, r.y, rtol, what + " output");
  if (r.dx.defined()) {
    expect_close(f.dx, r.dx, rtol, what + " dL/dx");
  }
  ASSERT_EQ(f.grads.size(), r.grads.size());
  for (size_t i = 0; i < f.grads.size(); ++i)
    expect_close(f.grads[i], r.grads[i], rtol, format("{} parameter {}", what, i));
}

void expect_bitwise(const Result& a, const Result& b, const std::string& what) {
  EXPECT_TRUE(torch::equal(a.y, b.y)) << what;
  if (a.dx.defined()) {
    EXPECT_TRUE(torch::equal(a.dx, b.dx)) << what;
  }
  for (size_t i = 0; i < a.grads.size(); ++i) EXPECT_TRUE(torch::equal(a.grads[i], b.grads[i])) << what << " " << i;
}

MlpConfig config(const std::string& activation, int width, int hidden, bool bias = true) {
  MlpConfig c;
  c.activation = activation;
  c.width = width;
  c.n_hidden_layers = hidden;
  c.bias = bias;
  c.slope = 0.1;
  c.beta = 2.0;
  return c;
}

const std::vector<std::string> kActivations = {"relu", "leaky_relu", "softplus", "silu", "none"};

TEST(FusedMlp, MatchesLibTorchInFloat64ForEveryActivationAndWidth) {
  const int tile = neural::fused_mlp_tile_rows();
  for (const std::string& act : kActivations)
    for (int width : {16, 24, 32, 64, 128})
      for (auto [in, out, hidden, bias] : {std::tuple{32, 16, 1, true}, std::tuple{3, 3, 2, true},
                                           std::tuple{35, 1, 3, false}}) {
        Pair p = make_pair(in, out, config(act, width, hidden, bias), torch::kFloat64);
        const int64_t n = tile + 5;  // one full tile and a partial one
        torch::Tensor x = torch::randn({n, in}, torch::kFloat64);
        torch::Tensor w = torch::randn({n, out}, torch::kFloat64);
        expect_results_close(run(*p.fused, x, w), run(*p.reference, x, w), 1e-12,
                             format("{} width {} {}->{} x{}", act, width, in, out, hidden));
      }
}

TEST(FusedMlp, Float32IsWithinRoundingOfTheFloat64Reference) {
  for (const std::string& act : kActivations)
    for (int width : {32, 64, 128}) {
      Pair p32 = make_pair(32, 3, config(act, width, 2), torch::kFloat32, 7);
      Pair p64 = make_pair(32, 3, config(act, width, 2), torch::kFloat64, 7);
      torch::Tensor x = torch::randn({1000, 32}, torch::kFloat64);
      torch::Tensor w = torch::randn({1000, 3}, torch::kFloat64);
      Result f = run(*p32.fused, x.to(torch::kFloat32), w.to(torch::kFloat32));
      Result r = run(*p64.reference, x, w);
      // Float32 rounding over sums of 1000 samples (weight gradients) and ~100 terms (values).
      expect_results_close(f, r, 2e-5, format("{} width {}", act, width));
      // LibTorch in float32 is no closer to float64 than the fused kernel.
      Result t = run(*p32.reference, x.to(torch::kFloat32), w.to(torch::kFloat32));
      expect_results_close(t, r, 2e-5, format("torch {} width {}", act, width));
    }
}

TEST(FusedMlp, GradientsMatchFiniteDifferences) {
  for (const char* act : {"softplus", "silu", "leaky_relu"}) {
    Pair p = make_pair(5, 2, config(act, 16, 2), torch::kFloat64, 3);
    torch::Tensor x = torch::randn({7, 5}, torch::kFloat64);
    torch::Tensor w = torch::randn({7, 2}, torch::kFloat64);
    auto f = [&](const torch::Tensor& xi) { return p.fused->forward(xi); };
    testing::expect_gradients_match(testing::autograd_gradient(f, x, w),
                                    testing::numeric_gradient(f, x, w, 1e-6), 1e-6, 1e-8,
                                    std::string("dL/dx ") + act);
    // The first hidden-to-hidden weight matrix by central differences too.
    torch::Tensor weight = p.fused->parameters()[2];
    const torch::Tensor saved = weight.detach().clone();
    Result r = run(*p.fused, x, w);
    torch::Tensor num = torch::zeros_like(saved);
    for (int64_t i = 0; i < saved.numel(); ++i) {
      torch::NoGradGuard no_grad;
      auto flat = weight.view({-1});
      const double v = saved.view({-1})[i].item<double>();
      flat[i] = v + 1e-6;
      const double fp = (p.fused->forward(x) * w).sum().item<double>();
      flat[i] = v - 1e-6;
      const double fm = (p.fused->forward(x) * w).sum().item<double>();
      flat[i] = v;
      num.view({-1})[i] = (fp - fm) / 2e-6;
    }
    testing::expect_gradients_match(r.grads[2], num, 1e-6, 1e-8, std::string("dL/dW1 ") + act);
  }
}

TEST(FusedMlp, OddBatchSizesAndTileBorders) {
  const int tile = neural::fused_mlp_tile_rows();
  Pair p = make_pair(32, 16, config("relu", 64, 1), torch::kFloat64);
  for (int64_t n : {int64_t{1}, int64_t{2}, int64_t{tile - 1}, int64_t{tile}, int64_t{tile + 1},
                    int64_t{5 * tile + 7}, int64_t{40 * tile + 3}}) {
    torch::Tensor x = torch::randn({n, 32}, torch::kFloat64);
    torch::Tensor w = torch::randn({n, 16}, torch::kFloat64);
    expect_results_close(run(*p.fused, x, w), run(*p.reference, x, w), 1e-12, format("n = {}", n));
  }
  // More tiles than gradient slices: slices hold several tiles.
  EXPECT_LT(neural::fused_mlp_slices(40 * tile + 3), 40);
  // An empty batch: an empty output and zero gradients.
  Result e = run(*p.fused, torch::zeros({0, 32}, torch::kFloat64), torch::zeros({0, 16}, torch::kFloat64));
  EXPECT_EQ(e.y.size(0), 0);
  for (const auto& g : e.grads) EXPECT_EQ(g.abs().max().item<double>(), 0.0);
}

TEST(FusedMlp, WithoutAnInputGradientTheParametersStillGetTheirs) {
  Pair p = make_pair(8, 3, config("relu", 32, 2), torch::kFloat64);
  torch::Tensor x = torch::randn({300, 8}, torch::kFloat64);
  torch::Tensor w = torch::randn({300, 3}, torch::kFloat64);
  expect_results_close(run(*p.fused, x, w, false), run(*p.reference, x, w, false), 1e-12, "no dx");
  // Inference (no autograd): the same values.
  torch::NoGradGuard no_grad;
  expect_close(p.fused->forward(x), p.reference->forward(x), 1e-12, "no grad");
}

TEST(FusedMlp, OneAndTwoThreadsGiveTheSameBits) {
  const int saved = num_threads();
  const int tile = neural::fused_mlp_tile_rows();
  for (const std::string act : {"relu", "silu"}) {
    Pair p = make_pair(32, 3, config(act, 64, 2), torch::kFloat32);
    torch::Tensor x = torch::randn({37 * tile + 11, 32});
    torch::Tensor w = torch::randn({37 * tile + 11, 3});
    set_num_threads(1);
    Result one = run(*p.fused, x, w);
    set_num_threads(2);
    Result two = run(*p.fused, x, w);
    set_num_threads(3);
    Result three = run(*p.fused, x, w);
    set_num_threads(saved);
    expect_bitwise(one, two, act + " 1 vs 2 threads");
    expect_bitwise(one, three, act + " 1 vs 3 threads");
  }
}

TEST(FusedMlp, NaNPropagatesAsInLibTorch) {
  Pair p = make_pair(4, 2, config("relu", 16, 1), torch::kFloat32);
  torch::Tensor x = torch::randn({10, 4});
  x[3][1] = std::numeric_limits<float>::quiet_NaN();
  torch::NoGradGuard no_grad;
  torch::Tensor f = p.fused->forward(x), r = p.reference->forward(x);
  EXPECT_TRUE(torch::equal(torch::isnan(f), torch::isnan(r)));
  EXPECT_TRUE(torch::isnan(f[3]).all().item<bool>());
  EXPECT_FALSE(torch::isnan(f[2]).any().item<bool>());
}

TEST(FusedMlp, SecondDerivativesAreAnExplicitError) {
  Pair p = make_pair(3, 1, config("silu", 16, 1), torch::kFloat64);
  torch::Tensor x = torch::randn({5, 3}, torch::kFloat64).requires_grad_(true);
  torch::Tensor y = p.fused->forward(x).sum();
  EXPECT_THROW(torch::autograd::grad({y}, {x}, {}, true, true), Error);
  // The LibTorch layers do second derivatives.
  torch::Tensor yr = p.reference->forward(x).sum();
  auto g = torch::autograd::grad({yr}, {x}, {}, true, true);
  EXPECT_NO_THROW(g[0].sum().backward());
}

TEST(FusedMlp, ConfigChoosesTheImplementation) {
  auto make = [](const std::string& yaml) {
    Config cfg = Config::parse(yaml, "<test>", "network");
    auto m = neural::create_mlp(cfg, 4, 2);
    cfg.check_unused();
    return m;
  };
  EXPECT_TRUE(make("{width: 64}")->fused());
  EXPECT_TRUE(make("{width: 128, implementation: auto}")->fused());
  EXPECT_FALSE(make("{width: 256}")->fused());
  EXPECT_TRUE(make("{width: 256, implementation: fused}")->fused());
  EXPECT_FALSE(make("{width: 64, implementation: torch}")->fused());
  EXPECT_THROW(make("{implementation: cuda}"), ConfigError);
}

}  // namespace
}  // namespace nrlab
