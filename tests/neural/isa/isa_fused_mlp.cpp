// The fused MLP's kernels built for one ISA (NRLAB_EXPECTED_SIMD: "avx2" or "sse"; see
// isa_fused_mlp_kernels.cpp) against a float64 reference written out here: forward, input
// gradient and weight gradients, in float64 and float32, for every activation, over several
// tiles and a partial one; bf16 within bfloat16's rounding; 1 and 2 threads alike.
#include <algorithm>
#include <cmath>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "core/base/parallel.h"
#include "neural/network/fused_mlp_kernels.h"

namespace nrlab::neural {
namespace {

bool cpu_runs_this_build() {
  __builtin_cpu_init();
  const std::string expected = NRLAB_EXPECTED_SIMD;
  if (expected == "avx2") return __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
  return true;
}

double act(FusedActivation a, double z, double slope, double beta) {
  switch (a) {
    case FusedActivation::Relu:
      return z > 0 ? z : 0;
    case FusedActivation::LeakyRelu:
      return z > 0 ? z : slope * z;
    case FusedActivation::Softplus:
      return beta * z > 20 ? z : std::log1p(std::exp(beta * z)) / beta;
    case FusedActivation::Silu:
      return z / (1 + std::exp(-z));
    case FusedActivation::None:
      return z;
  }
  return z;
}
double act_grad(FusedActivation a, double z, double slope, double beta) {
  switch (a) {
    case FusedActivation::Relu:
      return z > 0 ? 1 : 0;
    case FusedActivation::LeakyRelu:
      return z > 0 ? 1 : slope;
    case FusedActivation::Softplus:
      return beta * z > 20 ? 1 : 1 / (1 + std::exp(-beta * z));
    case FusedActivation::Silu: {
      const double s = 1 / (1 + std::exp(-z));
      return s * (1 + z * (1 - s));
    }
    case FusedActivation::None:
      return 1;
  }
  return 1;
}

/// A network, inputs and output gradients, and the float64 reference's results.
struct Problem {
  FusedMlpLayout layout;
  int64_t n = 0;
  std::vector<std::vector<double>> w, b;
  std::vector<double> x, dy;
  std::vector<double> y, dx;                // reference
  std::vector<std::vector<double>> dw, db;  // reference

  Problem(FusedActivation a, const std::vector<int>& dims, int64_t rows, bool bf16_inputs)
      : n(rows) {
    layout = make_fused_mlp_layout(dims, a, 0.1, 2.0, true);
    std::mt19937 rng(7);
    std::normal_distribution<double> normal(0, 0.5);
    auto draw = [&] {
      const double v = normal(rng);
      // bf16 runs compare against a reference on bf16-representable weights and inputs.
      return bf16_inputs ? double(round_to_bf16(float(v))) : v;
    };
    const int L = layout.n_layers();
    w.resize(L);
    b.resize(L);
    for (int i = 0; i < L; ++i) {
      w[i].resize(size_t(dims[i + 1]) * dims[i]);
      b[i].resize(size_t(dims[i + 1]));
      for (auto& v : w[i]) v = draw();
      for (auto& v : b[i]) v = draw();
    }
    x.resize(size_t(n) * dims[0]);
    dy.resize(size_t(n) * dims[L]);
    for (auto& v : x) v = draw();
    for (auto& v : dy) v = normal(rng);
    reference();
  }

  void reference() {
    const std::vector<int>& d = layout.dims;
    const int L = layout.n_layers();
    y.assign(size_t(n) * d[L], 0);
    dx.assign(size_t(n) * d[0], 0);
    dw.assign(L, {});
    db.assign(L, {});
    for (int i = 0; i < L; ++i) {
      dw[i].assign(w[i].size(), 0);
      db[i].assign(b[i].size(), 0);
    }
    for (int64_t s = 0; s < n; ++s) {
      std::vector<std::vector<double>> h(L + 1), z(L);
      h[0].assign(x.begin() + s * d[0], x.begin() + (s + 1) * d[0]);
      for (int i = 0; i < L; ++i) {
        z[i].resize(d[i + 1]);
        h[i + 1].resize(d[i + 1]);
        for (int o = 0; o < d[i + 1]; ++o) {
          double acc = b[i][o];
          for (int k = 0; k < d[i]; ++k) acc += w[i][size_t(o) * d[i] + k] * h[i][k];
          z[i][o] = acc;
          h[i + 1][o] = i + 1 < L ? act(layout.activation, acc, layout.slope, layout.beta) : acc;
        }
      }
      std::copy(h[L].begin(), h[L].end(), y.begin() + s * d[L]);
      std::vector<double> g(dy.begin() + s * d[L], dy.begin() + (s + 1) * d[L]);
      for (int i = L - 1; i >= 0; --i) {
        if (i + 1 < L)
          for (int o = 0; o < d[i + 1]; ++o)
            g[o] *= act_grad(layout.activation, z[i][o], layout.slope, layout.beta);
        std::vector<double> prev(d[i], 0);
        for (int o = 0; o < d[i + 1]; ++o) {
          db[i][o] += g[o];
          for (int k = 0; k < d[i]; ++k) {
            dw[i][size_t(o) * d[i] + k] += g[o] * h[i][k];
            prev[k] += g[o] * w[i][size_t(o) * d[i] + k];
          }
        }
        g = prev;
      }
      std::copy(g.begin(), g.end(), dx.begin() + s * d[0]);
    }
  }
};

/// The kernels' results in T.
template <class T>
struct Results {
  std::vector<T> y, dx;
  std::vector<std::vector<T>> dw, db;
};

template <class T>
Results<T> run(const Problem& p, const FusedMlpLayout& layout) {
  const int L = layout.n_layers();
  std::vector<std::vector<T>> w(L), b(L);
  FusedMlpParams<T> params;
  for (int i = 0; i < L; ++i) {
    w[i].assign(p.w[i].begin(), p.w[i].end());
    b[i].assign(p.b[i].begin(), p.b[i].end());
    params.weight.push_back(w[i].data());
    params.bias.push_back(b[i].data());
  }
  const std::vector<T> x(p.x.begin(), p.x.end()), dy(p.dy.begin(), p.dy.end());
  Results<T> r;
  r.y.assign(size_t(p.n) * layout.out_dims(), T(-7));
  r.dx.assign(size_t(p.n) * layout.in_dims(), T(-7));
  std::vector<T> saved(size_t(p.n * layout.saved_per_sample));
  fused_mlp_forward(layout, params, x.data(), p.n, r.y.data(), saved.data());
  FusedMlpGrads<T> grads;
  r.dw.resize(L);
  r.db.resize(L);
  for (int i = 0; i < L; ++i) {
    r.dw[i].assign(w[i].size(), T(-7));
    r.db[i].assign(b[i].size(), T(-7));
    grads.weight.push_back(r.dw[i].data());
    grads.bias.push_back(r.db[i].data());
  }
  fused_mlp_backward(layout, params, x.data(), p.n, saved.data(), dy.data(), r.dx.data(), grads);
  return r;
}

/// max |a - b| / max(1, |b|) over the elements.
template <class T>
double max_error(const std::vector<T>& a, const std::vector<double>& b) {
  EXPECT_EQ(a.size(), b.size());
  double e = 0;
  for (size_t i = 0; i < std::min(a.size(), b.size()); ++i)
    e = std::max(e, std::abs(double(a[i]) - b[i]) / std::max(1.0, std::abs(b[i])));
  return e;
}

/// RMS of a - b relative to the RMS of b.
template <class T>
double rms_error(const std::vector<T>& a, const std::vector<double>& b) {
  EXPECT_EQ(a.size(), b.size());
  double e = 0, s = 0;
  for (size_t i = 0; i < std::min(a.size(), b.size()); ++i) {
    e += (double(a[i]) - b[i]) * (double(a[i]) - b[i]);
    s += b[i] * b[i];
  }
  return std::sqrt(e / std::max(s, 1e-300));
}

template <class T>
void expect_close(const Results<T>& r, const Problem& p, double tol) {
  EXPECT_LT(max_error(r.y, p.y), tol) << "forward";
  EXPECT_LT(max_error(r.dx, p.dx), tol) << "input gradient";
  for (int i = 0; i < p.layout.n_layers(); ++i) {
    EXPECT_LT(max_error(r.dw[i], p.dw[i]), tol) << "weight gradient of layer " << i;
    EXPECT_LT(max_error(r.db[i], p.db[i]), tol) << "bias gradient of layer " << i;
  }
}

class FusedMlpIsa : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!cpu_runs_this_build())
      GTEST_SKIP() << "this CPU cannot run the " NRLAB_EXPECTED_SIMD " build";
    saved_threads_ = num_threads();
  }
  void TearDown() override {
    if (saved_threads_ > 0) set_num_threads(saved_threads_);
  }
  int saved_threads_ = 0;
};

TEST_F(FusedMlpIsa, KernelsAreTheExpectedIsa) {
  EXPECT_EQ(fused_mlp_simd_name().rfind(NRLAB_EXPECTED_SIMD, 0), 0u) << fused_mlp_simd_name();
  EXPECT_FALSE(fused_mlp_native_bf16());
}

TEST_F(FusedMlpIsa, MatchesTheFloat64ReferenceForEveryActivation) {
  const int64_t n = 3 * fused_mlp_tile_rows() + 5;  // three whole tiles and a partial one
  for (FusedActivation a :
       {FusedActivation::Relu, FusedActivation::LeakyRelu, FusedActivation::Softplus,
        FusedActivation::Silu, FusedActivation::None})
    for (const std::vector<int>& dims :
         {std::vector<int>{35, 24, 64, 3}, std::vector<int>{32, 64, 64, 16},
          std::vector<int>{5, 128, 1}}) {
      SCOPED_TRACE(testing::Message() << "activation " << int(a) << ", dims[0] " << dims[0]);
      const Problem p(a, dims, n, false);
      set_num_threads(1);
      expect_close(run<double>(p, p.layout), p, 1e-9);
      const Results<float> one = run<float>(p, p.layout);
      expect_close(one, p, 2e-4);
      set_num_threads(2);
      const Results<float> two = run<float>(p, p.layout);
      EXPECT_EQ(one.y, two.y);
      EXPECT_EQ(one.dx, two.dx);
      EXPECT_EQ(one.dw, two.dw);
      EXPECT_EQ(one.db, two.db);
    }
}

TEST_F(FusedMlpIsa, Bf16ForwardIsWithinBfloat16Rounding) {
  // Weights and inputs already bf16-representable: only the hidden activations are rounded
  // (relative 2^-9 each), so the output stays within a few 1e-3 of the float64 reference. The
  // backward multiplies rounded operands too (dL/dz and the activations): the gradients stay
  // within bf16's rounding of the reference, and 1 and 2 threads agree.
  const int64_t n = 2 * fused_mlp_tile_rows() + 3;
  const Problem p(FusedActivation::Relu, {32, 64, 64, 3}, n, true);
  FusedMlpLayout l = p.layout;
  l.bf16 = true;
  set_num_threads(1);
  const Results<float> r = run<float>(p, l);
  double scale = 0;
  for (double v : p.y) scale = std::max(scale, std::abs(v));
  double e = 0;
  for (size_t i = 0; i < p.y.size(); ++i) e = std::max(e, std::abs(double(r.y[i]) - p.y[i]));
  EXPECT_LT(e / scale, 2e-2);
  EXPECT_GT(e / scale, 0.0) << "no bf16 rounding happened";
  const Results<float> exact = run<float>(p, p.layout);
  EXPECT_LT(max_error(exact.y, p.y), 2e-4);
  // RMS errors relative to the reference's RMS (ReLU units whose pre-activation changed sign
  // move single gradient terms by whole products: element-wise bounds would be loose).
  // Measured: 0.48% to 0.92%; float32 runs 1.2e-7 to 2.3e-7.
  EXPECT_LT(rms_error(r.dx, p.dx), 3e-2);
  for (int i = 0; i < l.n_layers(); ++i) {
    EXPECT_LT(rms_error(r.dw[i], p.dw[i]), 3e-2) << "layer " << i;
    EXPECT_GT(rms_error(r.dw[i], p.dw[i]), 100 * rms_error(exact.dw[i], p.dw[i])) << "layer " << i << ": no bf16 rounding?";
  }
  set_num_threads(2);
  const Results<float> two = run<float>(p, l);
  EXPECT_EQ(r.dx, two.dx);
  EXPECT_EQ(r.dw, two.dw);
  EXPECT_EQ(r.db, two.db);
}

}  // namespace
}  // namespace nrlab::neural
