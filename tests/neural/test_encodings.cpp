// Encodings: every registered type (shapes, determinism, input checks, finite-difference
// gradients) from a table that must name each registered type, then known values per type.
// nrlab-test-labels: unit
#include <numbers>

#include "core/base/error.h"
#include "core/base/parallel.h"
#include "core/math/spherical_harmonics.h"
#include "neural/encoding/contraction.h"
#include "neural/encoding/encoding.h"
#include "tests/neural/gradcheck.h"
#include "tests/testing/testing.h"

namespace nrlab {
namespace {

using neural::create_encoding;
using neural::EncodingPtr;
constexpr double kPi = std::numbers::pi;

Config encoding_config(const std::string& yaml) {
  return Config::parse(yaml, "<test>", "encoding");
}

EncodingPtr make(const std::string& yaml, int in_dims) {
  Config cfg = encoding_config(yaml);
  EncodingPtr e = create_encoding(cfg, in_dims);
  cfg.check_unused();
  return e;
}

/// [N, D] float64 -> [N, D] values of `e` as a std::vector of rows (for readable checks).
std::vector<double> values(const torch::Tensor& t) {
  torch::Tensor c = t.detach().to(torch::kFloat64).contiguous();
  return {c.data_ptr<double>(), c.data_ptr<double>() + c.numel()};
}

// --- The table of cases: every registered encoding needs at least one row ---------------------

struct EncodingCase {
  std::string type;
  std::string yaml;  ///< config map, flow style; all of the type's keys where possible
  int in_dims = 3;
  double lo = -1, hi = 1;        ///< range of the random test inputs
  bool unit_directions = false;  ///< normalize the test inputs (direction encodings)
  bool float64 = true;           ///< accepts float64 inputs (else gradients are checked in float32)
  bool piecewise = false;        ///< has kinks: one-sided differences (either side may match)
  double step = 1e-6;            ///< finite-difference step
  double rtol = 1e-5, atol = 1e-6;
};

const std::vector<EncodingCase>& encoding_cases() {
  static const std::vector<EncodingCase> cases = {
      {.type = "identity", .yaml = "{type: identity, scale: 2, offset: 0.5}", .in_dims = 4},
      {.type = "frequency", .yaml = "{type: frequency, n_frequencies: 4, include_input: true}"},
      {.type = "spherical_harmonics",
       .yaml = "{type: spherical_harmonics, degree: 5}",
       .unit_directions = true},
      {.type = "spherical_harmonics",
       .yaml = "{type: spherical_harmonics, degree: 1}",
       .unit_directions = true},
      {.type = "oneblob", .yaml = "{type: oneblob, n_bins: 8}", .in_dims = 2, .lo = 0, .hi = 1},
      {.type = "triangle_wave",
       .yaml = "{type: triangle_wave, n_frequencies: 6}",
       .lo = 0,
       .hi = 1,
       .piecewise = true},
      {.type = "composite",
       .yaml = "{type: composite, nested: [{type: identity, n_dims_to_encode: 1}, "
               "{type: frequency, n_frequencies: 2, n_dims_to_encode: 2}, "
               "{type: spherical_harmonics, degree: 3}]}",
       .in_dims = 6},
      {.type = "contraction",
       .yaml = "{type: contraction, contraction: mipnerf360, norm: l2, radius: 1.5, "
               "nested: {type: frequency, n_frequencies: 3}}",
       .lo = -4,
       .hi = 4},
      {.type = "contraction",
       .yaml = "{type: contraction, contraction: mipnerf360, norm: linf, "
               "nested: {type: identity}}",
       .lo = -4,
       .hi = 4},
      {.type = "contraction",
       .yaml = "{type: contraction, contraction: log, radius: 0.5, max_distance: 100, "
               "nested: {type: oneblob, n_bins: 4}}",
       .lo = -50,
       .hi = 50},
      // Float32, trilinear (kinks at cell faces): coarse levels (finest cell 1/32) and a
      // table of order-one values, so a step of 1e-3 rarely crosses a face and the difference
      // quotient is far above float32 rounding. test_hashgrid.cpp checks the default sizes
      // against the reference and float64 differences.
      {.type = "hashgrid",
       .yaml = "{type: hashgrid, n_levels: 4, base_resolution: 4, per_level_scale: 2, "
               "log2_hashmap_size: 10, init_scale: 0.5}",
       .lo = 0,
       .hi = 1,
       .float64 = false,
       .piecewise = true,
       .step = 1e-3,
       .rtol = 2e-2,
       .atol = 2e-3},
  };
  return cases;
}

torch::Tensor test_inputs(const EncodingCase& c, int64_t n, torch::ScalarType dtype) {
  torch::manual_seed(7);
  torch::Tensor x = torch::rand({n, c.in_dims}, torch::kFloat64) * (c.hi - c.lo) + c.lo;
  if (c.unit_directions) x = x / x.norm(2, 1, true);
  return x.to(dtype);
}

/// One-sided differences of sum(f(x) * w) per element (sign +1: forward, -1: backward), with the
/// step actually represented in x's dtype.
torch::Tensor one_sided_gradient(const std::function<torch::Tensor(const torch::Tensor&)>& f,
                                 const torch::Tensor& x, const torch::Tensor& w, double step,
                                 double sign) {
  torch::NoGradGuard no_grad;
  torch::Tensor xc = x.detach().clone().contiguous();
  torch::Tensor g = torch::zeros({xc.numel()}, torch::kFloat64);
  auto flat = xc.view({-1});
  const double f0 = (f(xc) * w).sum().item<double>();
  for (int64_t i = 0; i < flat.numel(); ++i) {
    torch::Tensor v = flat[i].clone();
    flat[i] = v + sign * step;
    const double h = (flat[i] - v).item<double>();
    const double f1 = (f(xc) * w).sum().item<double>();
    flat[i] = v;
    g[i] = (f1 - f0) / h;
  }
  return g.view(x.sizes());
}

/// The gradient of sum(f(x) * w) by autograd; zero for an output that does not depend on x
/// (spherical_harmonics of degree 1 is a constant).
torch::Tensor input_gradient(const std::function<torch::Tensor(const torch::Tensor&)>& f,
                             const torch::Tensor& x, const torch::Tensor& w) {
  torch::Tensor xr = x.detach().clone().requires_grad_(true);
  torch::Tensor y = (f(xr) * w).sum();
  if (!y.requires_grad()) return torch::zeros_like(x);
  torch::Tensor g = torch::autograd::grad({y}, {xr}, {}, false, false, /*allow_unused=*/true)[0];
  return g.defined() ? g : torch::zeros_like(x);
}

TEST(Encodings, EveryRegisteredTypeHasATestCase) {
  for (const auto& name : neural::encodings().names()) {
    bool found = false;
    for (const auto& c : encoding_cases()) found |= c.type == name;
    EXPECT_TRUE(found) << "encoding '" << name
                       << "' is registered but has no row in encoding_cases(): add one";
  }
}

TEST(Encodings, ShapesDeterminismChecksAndGradientsOfEveryRegisteredType) {
  int checked = 0;
  for (const auto& c : encoding_cases()) {
    if (!neural::encodings().contains(c.type)) continue;  // e.g. hashgrid not merged yet
    SCOPED_TRACE(c.yaml);
    ++checked;
    EncodingPtr e = make(c.yaml, c.in_dims);
    // 1. Description and sizes.
    EXPECT_EQ(e->in_dims(), c.in_dims);
    EXPECT_GT(e->out_dim(), 0);
    EXPECT_EQ(e->to_string().rfind(c.type, 0), 0u) << e->to_string();
    EXPECT_FALSE(e->input_domain().empty());
    // 2. Output shape, dtype, finiteness; the same input twice gives identical outputs.
    const int64_t n = 5;
    torch::Tensor x = test_inputs(c, n, torch::kFloat32);
    torch::Tensor y = e->forward(x);
    EXPECT_EQ(y.sizes(), (std::vector<int64_t>{n, e->out_dim()}));
    EXPECT_EQ(y.scalar_type(), torch::kFloat32);
    EXPECT_TRUE(torch::isfinite(y).all().item<bool>());
    EXPECT_TRUE(torch::equal(y, e->forward(x.clone())));
    EXPECT_EQ(e->forward(x.narrow(0, 0, 0)).size(0), 0);  // an empty batch
    // 3. Input checks: wrong width, rank or dtype are bugs of the caller.
    EXPECT_THROW(e->forward(torch::zeros({n, c.in_dims + 1})), InternalError);
    EXPECT_THROW(e->forward(torch::zeros({c.in_dims})), InternalError);
    EXPECT_THROW(e->forward(torch::zeros({n, c.in_dims}, torch::kInt32)), InternalError);
    // 4. Gradients with respect to the inputs against finite differences.
    const auto dtype = c.float64 ? torch::kFloat64 : torch::kFloat32;
    torch::Tensor xg = test_inputs(c, 3, dtype);
    torch::manual_seed(11);
    torch::Tensor w = torch::randn({3, e->out_dim()}, dtype);
    auto f = [&](const torch::Tensor& t) { return e->forward(t); };
    torch::Tensor analytic = input_gradient(f, xg, w);
    if (!c.piecewise) {
      testing::expect_gradients_match(analytic, testing::numeric_gradient(f, xg, w, c.step), c.rtol,
                                      c.atol, c.type);
    } else {
      // A kink between x and x + h spoils one side only: accept either side.
      torch::Tensor fwd = one_sided_gradient(f, xg, w, c.step, 1.0);
      torch::Tensor bwd = one_sided_gradient(f, xg, w, c.step, -1.0);
      auto a = analytic.to(torch::kFloat64).view({-1});
      auto pf = fwd.view({-1}), pb = bwd.view({-1});
      for (int64_t i = 0; i < a.numel(); ++i) {
        const double ai = a[i].item<double>(), fi = pf[i].item<double>(), bi = pb[i].item<double>();
        EXPECT_TRUE(std::abs(ai - fi) <= c.atol + c.rtol * std::abs(fi) ||
                    std::abs(ai - bi) <= c.atol + c.rtol * std::abs(bi))
            << c.type << " element " << i << ": autograd " << ai << ", forward " << fi
            << ", backward " << bi;
      }
    }
    // 5. forward_known() with the value of a gradient-free forward(): the same value and,
    //    bit for bit, the same gradients (input and parameters) as forward().
    torch::Tensor known;
    {
      torch::NoGradGuard no_grad;
      known = e->forward(xg.to(torch::kFloat32));
    }
    auto grads = [&](bool use_known) {
      e->zero_grad();
      torch::Tensor xi = xg.to(torch::kFloat32).detach().requires_grad_(true);
      torch::Tensor out_y = use_known ? e->forward_known(xi, known) : e->forward(xi);
      // (spherical harmonics of degree 1 are a constant: no graph to go back through)
      if (out_y.requires_grad()) (out_y * w.to(torch::kFloat32)).sum().backward();
      std::vector<torch::Tensor> out = {out_y.detach(), xi.grad()};
      for (const auto& p : e->parameters()) out.push_back(p.grad().defined() ? p.grad().clone() : torch::Tensor());
      return out;
    };
    const auto direct = grads(false), reused = grads(true);
    ASSERT_EQ(direct.size(), reused.size());
    for (size_t i = 0; i < direct.size(); ++i) {
      ASSERT_EQ(direct[i].defined(), reused[i].defined()) << c.type << " tensor " << i;
      if (direct[i].defined()) {
        EXPECT_TRUE(torch::equal(direct[i], reused[i])) << c.type << " tensor " << i;
      }
    }
  }
  EXPECT_GE(checked, 7);
}

TEST(Encodings, UnknownTypeAndMissingTypeAreConfigErrors) {
  NR_EXPECT_THROW_MSG(make("{type: frequencies}", 3), ConfigError, "did you mean 'frequency'");
  NR_EXPECT_THROW_MSG(make("{n_frequencies: 3}", 3), ConfigError, "type");
  NR_EXPECT_THROW_MSG(make("{type: identity, scael: 2}", 3), ConfigError, "scael");
}

// --- identity ----------------------------------------------------------------------------------

TEST(IdentityEncoding, ScaleAndOffset) {
  torch::Tensor x = torch::tensor({{1.0, -2.0}}, torch::kFloat64);
  EXPECT_EQ(values(make("{type: identity}", 2)->forward(x)), (std::vector<double>{1, -2}));
  EXPECT_EQ(values(make("{type: identity, scale: 3, offset: -1}", 2)->forward(x)),
            (std::vector<double>{2, -7}));
}

// --- frequency ---------------------------------------------------------------------------------

TEST(FrequencyEncoding, ValuesByHand) {
  EncodingPtr e = make("{type: frequency, n_frequencies: 2, include_input: true}", 2);
  EXPECT_EQ(e->out_dim(), 2 + 2 * 2 * 2);
  torch::Tensor x = torch::tensor({{0.25, -0.5}}, torch::kFloat64);
  std::vector<double> expected = {0.25, -0.5,
                                  // x0: sin(pi x), cos(pi x), sin(2 pi x), cos(2 pi x)
                                  std::sin(kPi / 4), std::cos(kPi / 4), 1.0, 0.0,
                                  // x1
                                  -1.0, 0.0, 0.0, -1.0};
  std::vector<double> got = values(e->forward(x));
  ASSERT_EQ(got.size(), expected.size());
  for (size_t i = 0; i < got.size(); ++i) EXPECT_NEAR(got[i], expected[i], 1e-12) << i;
  // Without the input: 2 * F outputs per component.
  EXPECT_EQ(make("{type: frequency, n_frequencies: 3}", 4)->out_dim(), 4 * 6);
}

TEST(FrequencyEncoding, BadValues) {
  NR_EXPECT_THROW_MSG(make("{type: frequency, n_frequencies: 0}", 3), ConfigError,
                      "<test>:1:34: key 'n_frequencies': must be in [1, 24], got 0");
  NR_EXPECT_THROW_MSG(make("{type: frequency, n_frequencies: 25}", 3), ConfigError, "got 25");
  NR_EXPECT_THROW_MSG(make("{type: frequency, include_input: 1}", 3), ConfigError, "include_input");
}

// --- spherical_harmonics -----------------------------------------------------------------------

TEST(SphericalHarmonicsEncoding, DegreeIsTheNumberOfBands) {
  for (int degree = 1; degree <= 5; ++degree)
    EXPECT_EQ(make(format("{{type: spherical_harmonics, degree: {}}}", degree), 3)->out_dim(),
              degree * degree);
  EXPECT_EQ(make("{type: spherical_harmonics}", 3)->out_dim(), 16);  // instant-ngp's degree 4
}

TEST(SphericalHarmonicsEncoding, KnownValuesOnTheAxes) {
  EncodingPtr e = make("{type: spherical_harmonics, degree: 5}", 3);
  // On +z only the zonal functions (m = 0, index l^2 + l) are non-zero: sqrt((2l + 1) / (4 pi)).
  std::vector<double> z = values(e->forward(torch::tensor({{0.0, 0.0, 1.0}}, torch::kFloat64)));
  for (int l = 0; l <= 4; ++l)
    for (int m = -l; m <= l; ++m)
      EXPECT_NEAR(z[static_cast<size_t>(l * l + l + m)],
                  m == 0 ? std::sqrt((2 * l + 1) / (4 * kPi)) : 0.0, 1e-12)
          << "l " << l << " m " << m;
  // Band 1 is (-y, z, -x) * sqrt(3 / (4 pi)) (tcnn's signs); Y_2^2 on +x is sqrt(15 / (16 pi)).
  const double c1 = std::sqrt(3 / (4 * kPi));
  std::vector<double> x = values(e->forward(torch::tensor({{1.0, 0.0, 0.0}}, torch::kFloat64)));
  std::vector<double> y = values(e->forward(torch::tensor({{0.0, 1.0, 0.0}}, torch::kFloat64)));
  EXPECT_NEAR(x[3], -c1, 1e-12);
  EXPECT_NEAR(y[1], -c1, 1e-12);
  EXPECT_NEAR(x[8], std::sqrt(15 / (16 * kPi)), 1e-12);
  EXPECT_NEAR(y[8], -std::sqrt(15 / (16 * kPi)), 1e-12);
}

TEST(SphericalHarmonicsEncoding, MatchesTheCoreBasis) {
  torch::manual_seed(3);
  torch::Tensor d = torch::randn({16, 3});
  d = d / d.norm(2, 1, true);
  torch::Tensor y = make("{type: spherical_harmonics, degree: 5}", 3)->forward(d);
  for (int64_t i = 0; i < d.size(0); ++i) {
    float ref[25];
    sh_eval(4, Vec3f(d[i][0].item<float>(), d[i][1].item<float>(), d[i][2].item<float>()), ref);
    for (int k = 0; k < 25; ++k) EXPECT_NEAR(y[i][k].item<float>(), ref[k], 1e-6f) << k;
  }
}

TEST(SphericalHarmonicsEncoding, TheValuePathMatchesTheTensorPath) {
  // Without a gradient to the input the basis is evaluated per sample in one pass; with one,
  // by tensor operations (differentiable). The same values (float64: to rounding; float32:
  // the per-sample path rounds once, the tensor path per operation), for non-unit and
  // non-contiguous inputs too, on 1 and 2 threads.
  torch::manual_seed(4);
  for (int degree = 1; degree <= 5; ++degree) {
    EncodingPtr e = make(format("{{type: spherical_harmonics, degree: {}}}", degree), 3);
    torch::Tensor raw = torch::randn({10001, 4}, torch::kFloat64);
    raw = raw / raw.norm(2, 1, true) * (0.5 + torch::rand({10001, 1}, torch::kFloat64));  // lengths 0.5-1.5
    const torch::Tensor d = raw.narrow(1, 1, 3);  // strided rows, not unit
    torch::Tensor with_grad = e->forward(d.clone().requires_grad_(true)).detach();
    for (int threads : {1, 2}) {
      set_num_threads(threads);
      torch::NoGradGuard no_grad;
      EXPECT_LT((e->forward(d) - with_grad).abs().max().item<double>(), 1e-12) << degree;
      const torch::Tensor f = e->forward(d.to(torch::kFloat32));
      EXPECT_EQ(f.scalar_type(), torch::kFloat32);
      EXPECT_LT((f.to(torch::kFloat64) - with_grad).abs().max().item<double>(), 5e-5) << degree;
    }
    set_num_threads(0);
  }
}

TEST(SphericalHarmonicsEncoding, OrthonormalOnTheSphere) {
  // Quadrature: midpoint rule in z = cos(theta) (6000 nodes; the products are polynomials of
  // degree <= 8 in z, error h^2/24 |f'(1) - f'(-1)| < 1e-6) times 32 uniform nodes in phi (exact
  // for trigonometric polynomials of order < 32; products have order <= 8).
  const int nz = 6000, nphi = 32;
  torch::Tensor z = (torch::arange(nz, torch::kFloat64) + 0.5) * (2.0 / nz) - 1.0;
  torch::Tensor phi = torch::arange(nphi, torch::kFloat64) * (2 * kPi / nphi);
  auto grid = torch::meshgrid({z, phi}, "ij");
  torch::Tensor zz = grid[0].reshape({-1}), pp = grid[1].reshape({-1});
  torch::Tensor s = torch::sqrt(1 - zz * zz);
  torch::Tensor d = torch::stack({s * torch::cos(pp), s * torch::sin(pp), zz}, 1);
  torch::Tensor y = make("{type: spherical_harmonics, degree: 5}", 3)->forward(d);  // [M, 25]
  const double weight = (2.0 / nz) * (2 * kPi / nphi);                              // dz dphi
  torch::Tensor gram = torch::matmul(y.t(), y) * weight;
  torch::Tensor error = (gram - torch::eye(25, torch::kFloat64)).abs();
  EXPECT_LT(error.max().item<double>(), 1e-5) << gram;
}

TEST(SphericalHarmonicsEncoding, BadValues) {
  NR_EXPECT_THROW_MSG(make("{type: spherical_harmonics, degree: 0}", 3), ConfigError,
                      "key 'degree': must be in [1, 5]");
  NR_EXPECT_THROW_MSG(make("{type: spherical_harmonics, degree: 6}", 3), ConfigError, "got 6");
  NR_EXPECT_THROW_MSG(make("{type: spherical_harmonics}", 2), ConfigError,
                      "encodes 3D directions, but the input has 2 dimensions");
}

// --- oneblob -----------------------------------------------------------------------------------

TEST(OneBlobEncoding, BinsSumToOneAndPeakAtTheInput) {
  const int n = 8;
  EncodingPtr e = make("{type: oneblob, n_bins: 8}", 1);
  torch::Tensor x = torch::linspace(0, 1, 101, torch::kFloat64).unsqueeze(1);
  torch::Tensor y = e->forward(x);  // [101, 8]
  EXPECT_LT((y.sum(1) - 1).abs().max().item<double>(), 1e-12);
  EXPECT_GE(y.min().item<double>(), 0.0);
  // At a bin's centre the bin holds F(1/2) - F(-1/2) of the quartic kernel of radius one bin,
  // 15/16 (1 - 1/6 + 1/80), and each neighbour half of the rest.
  const double centre = 15.0 / 16.0 * (1 - 1.0 / 6 + 1.0 / 80);
  for (int k = 0; k < n; ++k) {
    std::vector<double> v = values(e->forward(torch::tensor({{(k + 0.5) / n}}, torch::kFloat64)));
    EXPECT_NEAR(v[static_cast<size_t>(k)], centre, 1e-12);
    EXPECT_NEAR(v[static_cast<size_t>((k + 1) % n)], (1 - centre) / 2, 1e-12);
    EXPECT_NEAR(v[static_cast<size_t>((k + n - 1) % n)], (1 - centre) / 2, 1e-12);
  }
  // tcnn's wrap-around: 0 and 1 encode alike, half in the first and half in the last bin.
  std::vector<double> at0 = values(e->forward(torch::tensor({{0.0}}, torch::kFloat64)));
  std::vector<double> at1 = values(e->forward(torch::tensor({{1.0}}, torch::kFloat64)));
  for (int k = 0; k < n; ++k)
    EXPECT_NEAR(at0[static_cast<size_t>(k)], at1[static_cast<size_t>(k)], 1e-12);
  EXPECT_NEAR(at0[0], 0.5, 1e-12);
  EXPECT_NEAR(at0[n - 1], 0.5, 1e-12);
  // Components are encoded one after the other.
  EXPECT_EQ(make("{type: oneblob, n_bins: 4}", 3)->out_dim(), 12);
}

TEST(OneBlobEncoding, BadValues) {
  NR_EXPECT_THROW_MSG(make("{type: oneblob, n_bins: 1}", 3), ConfigError,
                      "key 'n_bins': must be in [2, 4096], got 1");
}

// --- triangle_wave -----------------------------------------------------------------------------

TEST(TriangleWaveEncoding, ValuesByHandAndPeriod) {
  EncodingPtr e = make("{type: triangle_wave, n_frequencies: 4}", 1);
  auto at = [&](double x) { return values(e->forward(torch::tensor({{x}}, torch::kFloat64))); };
  // v = 2^(k-1) x + k/4, out = 4 |frac(v) - 1/2| - 1.
  EXPECT_EQ(at(0.0), (std::vector<double>{1, 0, -1, 0}));
  EXPECT_EQ(at(1.0), (std::vector<double>{-1, 0, -1, 0}));
  EXPECT_EQ(at(0.5), (std::vector<double>{0, 0, -1, 0}));
  // Every wave has period 2^(1-k) <= 2 and values in [-1, 1].
  torch::Tensor x = torch::rand({50, 1}, torch::kFloat64) * 4 - 2;
  torch::Tensor y = e->forward(x);
  EXPECT_LT((y - e->forward(x + 2)).abs().max().item<double>(), 1e-12);
  EXPECT_LE(y.abs().max().item<double>(), 1.0);
}

TEST(TriangleWaveEncoding, BadValues) {
  NR_EXPECT_THROW_MSG(make("{type: triangle_wave, n_frequencies: 0}", 3), ConfigError,
                      "key 'n_frequencies': must be in [1, 24], got 0");
}

// --- composite ---------------------------------------------------------------------------------

TEST(CompositeEncoding, EncodesConsecutiveSlices) {
  EncodingPtr e = make(
      "{type: composite, nested: [{type: identity, scale: 2, n_dims_to_encode: 2}, "
      "{type: frequency, n_frequencies: 2}]}",
      5);
  EncodingPtr first = make("{type: identity, scale: 2}", 2);
  EncodingPtr rest = make("{type: frequency, n_frequencies: 2}", 3);
  EXPECT_EQ(e->out_dim(), 2 + 12);
  torch::Tensor x = torch::rand({4, 5});
  torch::Tensor expected =
      torch::cat({first->forward(x.narrow(1, 0, 2)), rest->forward(x.narrow(1, 2, 3))}, 1);
  EXPECT_TRUE(torch::equal(e->forward(x), expected));
  EXPECT_NE(e->to_string().find("[2, 5): frequency"), std::string::npos) << e->to_string();
  EXPECT_TRUE(e->grid_parameters().empty());
}

TEST(CompositeEncoding, ForwardsNestedGridParameters) {
  if (!neural::encodings().contains("hashgrid")) GTEST_SKIP() << "no hashgrid registered";
  EncodingPtr grid = make("{type: hashgrid}", 3);
  EncodingPtr e = make(
      "{type: composite, nested: [{type: hashgrid, n_dims_to_encode: 3}, {type: identity}]}", 4);
  EXPECT_EQ(e->grid_parameters().size(), grid->grid_parameters().size());
  EncodingPtr c = make("{type: contraction, nested: {type: hashgrid}}", 3);
  EXPECT_EQ(c->grid_parameters().size(), grid->grid_parameters().size());
}

TEST(CompositeEncoding, SlicesMustAddUp) {
  NR_EXPECT_THROW_MSG(make("{type: composite}", 3), ConfigError, "needs `nested`");
  NR_EXPECT_THROW_MSG(make("{type: composite, nested: []}", 3), ConfigError, "is empty");
  NR_EXPECT_THROW_MSG(make("{type: composite, nested: [{type: identity, n_dims_to_encode: 2}, "
                           "{type: identity, n_dims_to_encode: 1}]}",
                           4),
                      ConfigError, "the slices take 3 input dimensions, but the input has 4");
  NR_EXPECT_THROW_MSG(
      make("{type: composite, nested: [{type: identity, n_dims_to_encode: 3}, {type: identity}]}",
           3),
      ConfigError, "but the input has 3");
  NR_EXPECT_THROW_MSG(make("{type: composite, nested: [{type: identity, n_dims_to_encode: 4}]}", 3),
                      ConfigError, "<test>:1:63: key 'nested.0.n_dims_to_encode'");
  NR_EXPECT_THROW_MSG(make("{type: composite, nested: [{type: identity}, {type: identity}]}", 3),
                      ConfigError,
                      "n_dims_to_encode is required for every nested encoding but the last");
  NR_EXPECT_THROW_MSG(make("{type: composite, nested: [{type: identity, n_dims_to_encode: 0}]}", 3),
                      ConfigError, "must be >= 1");
  // A nested encoding's own errors point into the list.
  NR_EXPECT_THROW_MSG(make("{type: composite, nested: [{type: identity, n_dims_to_encode: 1}, "
                           "{type: spherical_harmonics}]}",
                           3),
                      ConfigError, "the input has 2 dimensions");
}

// --- contraction -------------------------------------------------------------------------------

TEST(Contraction, MipNerf360IsContinuousAtTheUnitSphereAndBounded) {
  for (auto norm : {neural::ContractionNorm::L2, neural::ContractionNorm::LInf}) {
    SCOPED_TRACE(neural::to_string(norm));
    torch::manual_seed(5);
    torch::Tensor dir = torch::randn({20, 3}, torch::kFloat64);
    dir = norm == neural::ContractionNorm::L2 ? dir / dir.norm(2, 1, true)
                                              : dir / std::get<0>(dir.abs().max(1, true));
    // Inside: the identity.
    torch::Tensor inside = dir * 0.7;
    EXPECT_TRUE(torch::allclose(neural::contract_mipnerf360(inside, norm), inside));
    // Continuity at ||x|| = 1, from both sides.
    torch::Tensor a = neural::contract_mipnerf360(dir * (1 - 1e-9), norm);
    torch::Tensor b = neural::contract_mipnerf360(dir * (1 + 1e-9), norm);
    EXPECT_LT((a - b).abs().max().item<double>(), 1e-8);
    // Outside: radius 2 - 1/r along the same direction; the limit is the sphere (cube) of radius 2.
    for (double r : {1.5, 10.0, 1e6, 1e30}) {
      torch::Tensor c = neural::contract_mipnerf360(dir * r, norm);
      EXPECT_LT((c - dir * (2 - 1 / r)).abs().max().item<double>(), 1e-12 * (2 - 1 / r)) << r;
    }
  }
}

TEST(Contraction, MipNerf360GradientsAreFiniteAtTheOrigin) {
  torch::Tensor x = torch::zeros({2, 3}, torch::kFloat64).requires_grad_(true);
  neural::contract_mipnerf360(x).sum().backward();
  EXPECT_TRUE(torch::equal(x.grad(), torch::ones_like(x)));
  // Outside, the gradient matches finite differences (in the generic test too).
  auto f = [](const torch::Tensor& t) { return neural::contract_mipnerf360(t); };
  torch::Tensor p = torch::tensor({{3.0, -1.0, 0.5}, {0.1, 0.2, 0.3}}, torch::kFloat64);
  torch::Tensor w = torch::randn({2, 3}, torch::kFloat64);
  testing::expect_gradients_match(testing::autograd_gradient(f, p, w),
                                  testing::numeric_gradient(f, p, w, 1e-6), 1e-6, 1e-8, "l2");
}

TEST(Contraction, LogIsOddMonotoneWithUnitSlopeAtZero) {
  torch::Tensor x =
      torch::tensor({0.0, std::numbers::e - 1, -(std::numbers::e - 1), 1e30}, torch::kFloat64);
  std::vector<double> c = values(neural::contract_log(x));
  EXPECT_EQ(c[0], 0.0);
  EXPECT_NEAR(c[1], 1.0, 1e-15);
  EXPECT_NEAR(c[2], -1.0, 1e-15);
  EXPECT_NEAR(c[3], std::log1p(1e30), 1e-12);
  torch::Tensor z = torch::zeros({3}, torch::kFloat64).requires_grad_(true);
  neural::contract_log(z).sum().backward();
  EXPECT_TRUE(torch::equal(z.grad(), torch::ones_like(z)));  // not sign(0) = 0
  torch::Tensor r = torch::linspace(-100, 100, 1001, torch::kFloat64);
  EXPECT_TRUE((neural::contract_log(r).diff() > 0).all().item<bool>());
}

TEST(ContractionEncoding, MapsEverythingIntoTheUnitCube) {
  torch::Tensor far =
      torch::tensor({{1e8, -1e8, 3.0}, {0.0, 0.0, 0.0}, {-1e30, 0.5, 2.0}}, torch::kFloat64);
  // mip-NeRF 360: (contract(x / radius) + 2) / 4.
  EncodingPtr m = make("{type: contraction, nested: {type: identity}}", 3);
  torch::Tensor u = m->forward(far);
  EXPECT_GE(u.min().item<double>(), 0.0);
  EXPECT_LE(u.max().item<double>(), 1.0);
  EXPECT_EQ(values(u.narrow(0, 1, 1)), (std::vector<double>{0.5, 0.5, 0.5}));
  // L-inf: the corner direction reaches the cube's corner.
  EncodingPtr l = make("{type: contraction, norm: linf, nested: {type: identity}}", 3);
  std::vector<double> corner =
      values(l->forward(torch::tensor({{1e12, 1e12, -1e12}}, torch::kFloat64)));
  EXPECT_NEAR(corner[0], 1.0, 1e-9);
  EXPECT_NEAR(corner[2], 0.0, 1e-9);
  // log: +-max_distance map to 1 and 0; the radius scales the input first.
  EncodingPtr g = make(
      "{type: contraction, contraction: log, radius: 2, max_distance: 1000, nested: {type: "
      "identity}}",
      1);
  EXPECT_NEAR(values(g->forward(torch::tensor({{1000.0}}, torch::kFloat64)))[0], 1.0, 1e-12);
  EXPECT_NEAR(values(g->forward(torch::tensor({{-1000.0}}, torch::kFloat64)))[0], 0.0, 1e-12);
  EXPECT_NEAR(values(g->forward(torch::tensor({{2.0}}, torch::kFloat64)))[0],
              0.5 + 0.5 * std::log(2.0) / std::log1p(500.0), 1e-12);
  EXPECT_NE(g->to_string().find("contraction(log"), std::string::npos);
}

TEST(ContractionEncoding, BadValues) {
  NR_EXPECT_THROW_MSG(make("{type: contraction}", 3), ConfigError, "needs `nested`");
  NR_EXPECT_THROW_MSG(make("{type: contraction, contraction: sphere, nested: {type: identity}}", 3),
                      ConfigError, "contraction");
  NR_EXPECT_THROW_MSG(make("{type: contraction, radius: 0, nested: {type: identity}}", 3),
                      ConfigError, "key 'radius': must be positive");
  NR_EXPECT_THROW_MSG(
      make("{type: contraction, contraction: log, max_distance: 0.5, nested: {type: identity}}", 3),
      ConfigError, "must be finite and greater than radius");
  // `norm` belongs to mipnerf360: with `log` nobody reads it.
  NR_EXPECT_THROW_MSG(
      make("{type: contraction, contraction: log, norm: l2, nested: {type: identity}}", 3),
      ConfigError, "norm");
  NR_EXPECT_THROW_MSG(make("{type: contraction, nested: {type: spherical_harmonics}}", 2),
                      ConfigError, "the input has 2 dimensions");
}

}  // namespace
}  // namespace nrlab
