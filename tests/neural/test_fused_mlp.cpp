// The fused CPU MLP against LibTorch's layers (float64 and float32), finite differences, tile
// borders and odd batch sizes, thread counts, NaN and second derivatives; the bf16 forward
// against its definition.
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
  // Narrow outputs (at most 4: their own AVX-512 product) after widths that are and are not
  // multiples of 16, a single layer reading x directly (35 inputs), 1000 rows (not a multiple
  // of 16).
  for (const std::string& act : kActivations)
    for (int width : {24, 32, 64, 128})
      for (auto [in, out, hidden] : {std::tuple{32, 3, 2}, std::tuple{35, 4, 1}, std::tuple{35, 1, 0},
                                     std::tuple{7, 5, 1}}) {
        Pair p32 = make_pair(in, out, config(act, width, hidden), torch::kFloat32, 7);
        Pair p64 = make_pair(in, out, config(act, width, hidden), torch::kFloat64, 7);
        torch::Tensor x = torch::randn({1000, in}, torch::kFloat64);
        torch::Tensor w = torch::randn({1000, out}, torch::kFloat64);
        Result f = run(*p32.fused, x.to(torch::kFloat32), w.to(torch::kFloat32));
        Result r = run(*p64.reference, x, w);
        // Float32 rounding over sums of 1000 samples (weight gradients) and ~100 terms (values).
        const std::string what = format("{} width {} {}->{} x{}", act, width, in, out, hidden);
        expect_results_close(f, r, 2e-5, what);
        // LibTorch in float32 is no closer to float64 than the fused kernel.
        Result t = run(*p32.reference, x.to(torch::kFloat32), w.to(torch::kFloat32));
        expect_results_close(t, r, 2e-5, "torch " + what);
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

/// t rounded to bfloat16 element by element (through float32).
torch::Tensor round_bf16(const torch::Tensor& t) {
  torch::Tensor f = t.to(torch::kFloat32).contiguous().clone();
  float* p = f.data_ptr<float>();
  for (int64_t i = 0; i < f.numel(); ++i) p[i] = neural::round_to_bf16(p[i]);
  return f.to(t.scalar_type());
}

/// The hidden activation of config() in float64.
torch::Tensor hidden_activation(const std::string& act, const torch::Tensor& z) {
  if (act == "relu") return torch::relu(z);
  if (act == "leaky_relu") return torch::leaky_relu(z, 0.1);
  if (act == "softplus") return torch::softplus(z, 2.0, 20.0);
  if (act == "silu") return torch::silu(z);
  return z;
}

/// The bf16 forward's definition in float64: every layer multiplies its input and weights
/// rounded to bf16 (the sums exact).
torch::Tensor bf16_reference(Mlp& reference, const std::string& act, const torch::Tensor& x, bool bias) {
  torch::NoGradGuard no_grad;
  auto params = reference.parameters();
  const size_t per_layer = bias ? 2 : 1, layers = params.size() / per_layer;
  torch::Tensor h = x.to(torch::kFloat64);
  for (size_t i = 0; i < layers; ++i) {
    const torch::Tensor w = round_bf16(params[per_layer * i].to(torch::kFloat64));
    h = torch::matmul(round_bf16(h), w.t());
    if (bias) h = h + params[per_layer * i + 1].to(torch::kFloat64);
    if (i + 1 < layers) h = hidden_activation(act, h);
  }
  return h;
}

TEST(FusedMlp, RoundToBf16IsRoundToNearestEven) {
  EXPECT_EQ(neural::round_to_bf16(1.f), 1.f);
  EXPECT_EQ(neural::round_to_bf16(1.f + 0x1p-7f), 1.f + 0x1p-7f);        // representable
  EXPECT_EQ(neural::round_to_bf16(1.f + 0x1p-8f), 1.f);                  // tie: to even
  EXPECT_EQ(neural::round_to_bf16(1.f + 3 * 0x1p-8f), 1.f + 0x1p-6f);    // tie: to even (up)
  EXPECT_EQ(neural::round_to_bf16(1.f + 0x1p-8f + 0x1p-20f), 1.f + 0x1p-7f);  // above the tie
  EXPECT_EQ(neural::round_to_bf16(-2.5f), -2.5f);
  EXPECT_EQ(neural::round_to_bf16(std::numeric_limits<float>::infinity()), std::numeric_limits<float>::infinity());
  EXPECT_EQ(neural::round_to_bf16(std::numeric_limits<float>::max()), std::numeric_limits<float>::infinity());
  EXPECT_TRUE(std::isnan(neural::round_to_bf16(std::numeric_limits<float>::quiet_NaN())));
  EXPECT_TRUE(std::isnan(neural::round_to_bf16(-std::numeric_limits<float>::quiet_NaN())));
}

TEST(FusedMlp, Bf16ForwardMultipliesRoundedInputsAndWeights) {
  // Against the definition in float64 (bf16_reference): the kernel's sums are float32, and a
  // hidden value computed in float32 now and then rounds to the other neighbouring bf16 than
  // its float64 counterpart, so the RMS error (relative to the output's scale) is at most 3e-4
  // (measured: up to 8e-5) and the largest within a few bf16 steps of single terms. Against the
  // unrounded MLP the error is bf16's: measured 3e-3 to 7e-3 RMS; the test wants 1e-4 to 2e-2. Odd input sizes (3, 35) read a padding
  // column; several tiles and a partial one.
  const int tile = neural::fused_mlp_tile_rows();
  for (const std::string& act : kActivations)
    for (int width : {16, 24, 64, 128})
      for (auto [in, out, hidden, bias] : {std::tuple{32, 16, 1, true}, std::tuple{3, 3, 2, true},
                                           std::tuple{35, 1, 3, false}}) {
        MlpConfig c = config(act, width, hidden, bias);
        c.precision = "bf16";
        Pair p = make_pair(in, out, c, torch::kFloat32);
        const torch::Tensor x = torch::randn({3 * tile + 7, in});
        torch::NoGradGuard no_grad;
        const torch::Tensor y = p.fused->forward(x).to(torch::kFloat64);
        const torch::Tensor exact = p.reference->forward(x).to(torch::kFloat64);
        const torch::Tensor ref = bf16_reference(*p.reference, act, x, bias);
        const double scale = ref.pow(2).mean().sqrt().item<double>();
        const double rms_error = (y - ref).pow(2).mean().sqrt().item<double>() / scale;
        const double max = (y - ref).abs().max().item<double>() / scale;
        const double rms_exact = (y - exact).pow(2).mean().sqrt().item<double>() / scale;
        const std::string what = format("{} width {} {}->{} x{}", act, width, in, out, hidden);
        EXPECT_LE(rms_error, 3e-4) << what;
        EXPECT_LE(max, 2e-2) << what;
        EXPECT_GT(rms_exact, 1e-4) << what << ": no bf16 rounding?";
        EXPECT_LT(rms_exact, 2e-2) << what;
      }
}

/// The hidden activation's derivative at its input z, in float64 (softplus: 1 above beta z > 20).
torch::Tensor activation_derivative(const std::string& act, const torch::Tensor& z) {
  if (act == "relu") return (z > 0).to(z.scalar_type());
  if (act == "leaky_relu") return torch::where(z > 0, torch::ones_like(z), torch::full_like(z, 0.1));
  if (act == "softplus") return torch::where(2.0 * z > 20.0, torch::ones_like(z), torch::sigmoid(2.0 * z));
  if (act == "silu") {
    const torch::Tensor s = torch::sigmoid(z);
    return s * (1 + z * (1 - s));
  }
  return torch::ones_like(z);
}

/// The bf16 backward's definition in float64, on the bf16 forward's activations: every product
/// (weight gradient dz^T h and input gradient dz W) multiplies its operands rounded to bf16;
/// bias gradients and activation derivatives are exact. Returns the parameter gradients (in
/// parameters() order) and dL/dx for dL/dy = w. With `round_products` false the backward's
/// operands stay exact (a float32 backward's definition).
std::pair<std::vector<torch::Tensor>, torch::Tensor> bf16_backward_reference(Mlp& reference, const std::string& act,
                                                                             const torch::Tensor& x,
                                                                             const torch::Tensor& w, bool bias,
                                                                             bool round_products = true) {
  auto rb = [&](const torch::Tensor& t) { return round_products ? round_bf16(t) : t; };
  torch::NoGradGuard no_grad;
  auto params = reference.parameters();
  const size_t per_layer = bias ? 2 : 1, layers = params.size() / per_layer;
  std::vector<torch::Tensor> weights, h = {x.to(torch::kFloat64)}, z;
  for (size_t i = 0; i < layers; ++i) {
    weights.push_back(params[per_layer * i].to(torch::kFloat64));
    torch::Tensor zi = torch::matmul(round_bf16(h.back()), round_bf16(weights[i]).t());
    if (bias) zi = zi + params[per_layer * i + 1].to(torch::kFloat64);
    z.push_back(zi);
    if (i + 1 < layers) h.push_back(hidden_activation(act, zi));
  }
  std::vector<torch::Tensor> grads(params.size());
  torch::Tensor g = w.to(torch::kFloat64);
  for (size_t i = layers; i-- > 0;) {
    grads[per_layer * i] = torch::matmul(rb(g).t(), rb(h[i]));
    if (bias) grads[per_layer * i + 1] = g.sum(0);
    g = torch::matmul(rb(g), rb(weights[i]));
    if (i > 0) g = g * activation_derivative(act, z[i - 1]);
  }
  return {grads, g};
}

TEST(FusedMlp, Bf16BackwardMultipliesRoundedOperands) {
  // Against the definition (bf16_backward_reference) the kernel differs by float32 sums and
  // by the intermediate values that round to the other neighbouring bf16: RMS errors relative
  // to each gradient's RMS at most 2e-3 (measured: 1e-8 to 6.5e-4). Against a float64 backward
  // of the same (bf16) forward, which keeps every operand exact, the difference is bf16's: more
  // than 5e-4 (measured 1.2e-3 to 1.1e-2), so the backward does round. Several tiles and a
  // partial one with an odd row count (a half-filled pair of samples); odd input sizes.
  const int tile = neural::fused_mlp_tile_rows();
  auto rms_ratio = [](const torch::Tensor& a, const torch::Tensor& b) {
    return (a.to(torch::kFloat64) - b).pow(2).mean().sqrt().item<double>() /
           std::max(b.pow(2).mean().sqrt().item<double>(), 1e-30);
  };
  for (const std::string& act : kActivations)
    for (int width : {16, 64, 128})
      for (auto [in, out, hidden, bias] : {std::tuple{32, 3, 2, true}, std::tuple{35, 16, 1, false},
                                           std::tuple{3, 1, 3, true}}) {
        MlpConfig c = config(act, width, hidden, bias);
        c.precision = "bf16";
        Pair p = make_pair(in, out, c, torch::kFloat32);
        const torch::Tensor x = torch::randn({3 * tile + 7, in});
        const torch::Tensor w = torch::randn({x.size(0), out});
        const Result r = run(*p.fused, x, w);
        const auto [ref_grads, ref_dx] = bf16_backward_reference(*p.reference, act, x, w, bias);
        const auto [exact_grads, exact_dx] = bf16_backward_reference(*p.reference, act, x, w, bias, false);
        const size_t per_layer = bias ? 2 : 1;
        const std::string what = format("{} width {} {}->{} x{}", act, width, in, out, hidden);
        EXPECT_LE(rms_ratio(r.dx, ref_dx), 2e-3) << what << " dL/dx";
        for (size_t i = 0; i < ref_grads.size(); ++i)
          EXPECT_LE(rms_ratio(r.grads[i], ref_grads[i]), 2e-3) << what << " parameter " << i;
        // Weight gradients (biases are exact) and dL/dx differ from unrounded products'.
        EXPECT_GT(rms_ratio(r.dx, exact_dx), 5e-4) << what << " dL/dx: no bf16 rounding?";
        for (size_t i = 0; i < exact_grads.size(); i += per_layer)
          EXPECT_GT(rms_ratio(r.grads[i], exact_grads[i]), 5e-4) << what << " weight " << i << ": no bf16 rounding?";
      }
}

TEST(FusedMlp, Bf16TrainsOnAnyThreadCount) {
  // Both passes multiply in bf16: the gradients are close to the float32 run's, and 1 and 2
  // threads give the same bits.
  const int saved = num_threads();
  MlpConfig c = config("relu", 64, 2);
  c.precision = "bf16";
  Pair p = make_pair(32, 3, c, torch::kFloat32);
  Pair f = make_pair(32, 3, config("relu", 64, 2), torch::kFloat32);  // the same weights
  const torch::Tensor x = torch::randn({20 * neural::fused_mlp_tile_rows() + 3, 32});
  const torch::Tensor w = torch::randn({x.size(0), 3});
  set_num_threads(1);
  Result one = run(*p.fused, x, w);
  set_num_threads(2);
  Result two = run(*p.fused, x, w);
  set_num_threads(saved);
  expect_bitwise(one, two, "bf16 1 vs 2 threads");
  Result full = run(*f.fused, x, w);
  EXPECT_FALSE(torch::equal(one.y, full.y));
  // RMS differences relative to the float32 run's RMS: bf16's rounding, plus ReLU units whose
  // pre-activation changed sign (each such flip moves dL/dx by a whole weight column, so
  // element-wise bounds would be loose).
  auto rms_ratio = [](const torch::Tensor& a, const torch::Tensor& b) {
    return (a - b).pow(2).mean().sqrt().item<double>() / b.pow(2).mean().sqrt().item<double>();
  };
  // Measured with a float32 backward: 0.45% for the output, 6.3% for dL/dx, 4-5.6% for the
  // first layers' gradients (this net's weights, N(0, 0.25), are large: many units sit near
  // their kink); the bf16 backward adds about 0.5%.
  EXPECT_LT(rms_ratio(one.y, full.y), 2e-2);
  EXPECT_LT(rms_ratio(one.dx, full.dx), 0.15);
  for (size_t i = 0; i < full.grads.size(); ++i) EXPECT_LT(rms_ratio(one.grads[i], full.grads[i]), 0.15) << i;
  EXPECT_NE(p.fused->to_string().find("fused bf16"), std::string::npos) << p.fused->to_string();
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
  EXPECT_TRUE(make("{width: 64, precision: bf16}")->fused());
  EXPECT_TRUE(make("{width: 256, implementation: fused, precision: bf16}")->fused());
  NR_EXPECT_THROW_MSG(make("{width: 64, implementation: torch, precision: bf16}"), ConfigError, "fused MLP only");
  NR_EXPECT_THROW_MSG(make("{width: 256, precision: bf16}"), ConfigError, "implementation: fused");
  EXPECT_THROW(make("{precision: fp16}"), ConfigError);
}

}  // namespace
}  // namespace nrlab
