// Piecewise-constant 1D and 2D distributions: normalization, sampling, densities, inversion,
// zero pieces, the all-zero fallback and invalid input.
#include <cmath>
#include <vector>

#include "core/base/error.h"
#include "core/sampling/distribution.h"
#include "core/sampling/pcg32.h"
#include "tests/testing/testing.h"

namespace nrlab {
namespace {

constexpr float kLastU = 1 - 0x1p-24f;

/// u values from 0 to 1 - 2^-24 in `n` steps.
std::vector<float> u_grid(int n) {
  std::vector<float> g;
  for (int k = 0; k < n; ++k) g.push_back(static_cast<float>(k) / static_cast<float>(n));
  g.push_back(kLastU);
  return g;
}

/// One float ulp at x (the spacing of floats there).
float ulp(float x) {
  return next_float_up(std::abs(x)) - std::abs(x);
}

TEST(Distribution1D, NormalizationCdfAndDensities) {
  const std::vector<float> f = {1, 3, 0, 4};
  Distribution1D d(f, 0, 2);
  EXPECT_EQ(d.size(), 4);
  EXPECT_DOUBLE_EQ(d.integral(), 4.0);  // (1 + 3 + 0 + 4) * 0.5
  EXPECT_FALSE(d.is_uniform_fallback());
  const std::vector<double> cdf = {0, 0.125, 0.5, 0.5, 1};
  for (size_t i = 0; i < cdf.size(); ++i) EXPECT_DOUBLE_EQ(d.cdf()[i], cdf[i]);
  EXPECT_FLOAT_EQ(d.pmf(1), 0.375f);
  EXPECT_FLOAT_EQ(d.pdf(0.75f), 0.75f);  // 3 / 4
  EXPECT_EQ(d.pdf(1.25f), 0.f);
  EXPECT_EQ(d.pdf(-0.1f), 0.f);
  EXPECT_EQ(d.pdf(2.1f), 0.f);
  // The density integrates to 1 (midpoint rule on cells inside the pieces: exact).
  double integral = 0;
  for (int i = 0; i < 400; ++i) integral += d.pdf((i + 0.5f) / 200) / 200.0;
  EXPECT_NEAR(integral, 1.0, 1e-6);
  EXPECT_NE(d.to_string().find("n=4"), std::string::npos);
}

TEST(Distribution1D, SamplesInvertAndAgreeWithPdf) {
  const std::vector<float> f = {0, 2, 0.5f, 0, 0, 7, 1e-3f, 3, 0};
  Distribution1D d(f, -1, 3);
  for (float u : u_grid(4096)) {
    auto s = d.sample_continuous(u);
    ASSERT_GE(s.x, -1.f);
    ASSERT_LT(s.x, 3.f);
    // Zero pieces are never chosen, and the reported density is the pdf at x.
    ASSERT_GT(f[static_cast<size_t>(s.offset)], 0.f) << u;
    ASSERT_EQ(d.offset_of(s.x), s.offset);
    ASSERT_EQ(s.pdf, d.pdf(s.x));
    // invert(x) recovers u up to the density times x's rounding (u' = cdf(x), du = pdf dx).
    EXPECT_NEAR(d.invert(s.x), u, 1e-6 + 2.0 * s.pdf * ulp(s.x)) << u;
    // Discrete sampling picks the same piece; the remapped u is a fresh uniform sample.
    auto k = d.sample_discrete(u);
    EXPECT_EQ(k.index, s.offset);
    EXPECT_FLOAT_EQ(k.pmf, d.pmf(k.index));
    EXPECT_GE(k.u_remapped, 0.f);
    EXPECT_LT(k.u_remapped, 1.f);
  }
  // sample(invert(x)) == x in pieces with positive value.
  Pcg32 rng(3, 1);
  for (int i = 0; i < 10000; ++i) {
    float x = -1 + 4 * rng.next_float();
    if (d.pdf(x) == 0) continue;
    float u = d.invert(x);
    // x moves by the rounding of u (2^-25 near 1) over the density, plus x's own ulp.
    EXPECT_NEAR(d.sample_continuous(u).x, x, 0x1p-24 / d.pdf(x) + 2 * ulp(x)) << x;
  }
  EXPECT_EQ(d.invert(3.f), kLastU);
  EXPECT_EQ(d.invert(-1.f), 0.f);
}

TEST(Distribution1D, AllZeroFallsBackToUniform) {
  const std::vector<float> f(5, 0.f);
  Distribution1D d(f, 2, 4);
  EXPECT_TRUE(d.is_uniform_fallback());
  EXPECT_EQ(d.integral(), 0.0);
  for (float u : u_grid(100)) {
    auto s = d.sample_continuous(u);
    EXPECT_NEAR(s.x, 2 + 2 * u, 1e-6f);
    EXPECT_FLOAT_EQ(s.pdf, 0.5f);
    EXPECT_FLOAT_EQ(d.sample_discrete(u).pmf, 0.2f);
  }
  EXPECT_FLOAT_EQ(d.pdf(3.3f), 0.5f);
}

TEST(Distribution1D, RejectsInvalidInput) {
  NR_EXPECT_THROW_MSG(Distribution1D(std::vector<float>{1, -2, 3}), InternalError,
                      "value -2 at index 1 is negative or not finite");
  NR_EXPECT_THROW_MSG(Distribution1D(std::vector<float>{1, std::nanf("")}), InternalError,
                      "not finite");
  NR_EXPECT_THROW_MSG(Distribution1D(std::vector<float>{1, kInfinity}), InternalError,
                      "not finite");
  NR_EXPECT_THROW_MSG(Distribution1D(std::vector<float>{}), InternalError, "at least one value");
  NR_EXPECT_THROW_MSG(Distribution1D(std::vector<float>{1}, 1, 1), InternalError, "empty domain");
}

TEST(Distribution1D, DoubleCdfKeepsSmallPiecesOfLargeTables) {
  // 2^20 pieces of value 1 and one of 1e-6: a float cdf would lose the small one.
  std::vector<float> f(1 << 20, 1.f);
  f[123456] = 1e-6f;
  Distribution1D d(f);
  double expected = 1e-6 / ((1 << 20) - 1 + 1e-6);
  EXPECT_NEAR(d.pmf(123456), expected, 1e-3 * expected);
  EXPECT_EQ(d.cdf().back(), 1.0);
}

/// The probability with which AliasTable::sample returns each index, exactly: u runs over
/// every float of the form k 2^-24 (what the samplers produce), in `steps` equal strides.
std::vector<double> alias_frequencies(const AliasTable& t, int steps) {
  std::vector<double> freq(static_cast<size_t>(t.size()), 0.0);
  for (int k = 0; k < steps; ++k) {
    const float u = static_cast<float>((static_cast<int64_t>(k) << 24) / steps) * 0x1p-24f;
    freq[static_cast<size_t>(t.sample(u).first)] += 1.0 / steps;
  }
  return freq;
}

TEST(AliasTable, ProbabilitiesAreTheNormalizedWeights) {
  // Sizes that are and are not powers of two, zeros at the ends and inside, one huge weight.
  const std::vector<std::vector<float>> cases = {
      {1}, {0, 3}, {2, 0}, {1, 1, 1}, {0.5f, 2, 0, 7, 1, 0.05f, 0, 3, 4, 0.2f},
      {1e-30f, 1, 1e30f}, {5, 5, 5, 5, 5, 5, 5, 0}, {0, 1, 1, 1, 1, 1, 1}};
  for (const auto& w : cases) {
    AliasTable t(w);
    double sum = 0;
    for (float v : w) sum += v;
    const std::vector<double> freq = alias_frequencies(t, 1 << 20);
    for (size_t i = 0; i < w.size(); ++i) {
      EXPECT_FLOAT_EQ(t.pmf(static_cast<int>(i)), static_cast<float>(w[i] / sum));
      // Each u is one of 2^20 strides: frequencies are exact up to that resolution.
      EXPECT_NEAR(freq[i], w[i] / sum, 2.0 * w.size() / (1 << 20)) << "weight " << w[i];
      if (w[i] == 0) {
        EXPECT_EQ(freq[i], 0.0) << "an index of weight 0 was returned";
      }
    }
    // sample() reports the pmf of what it returns; u near 1 stays in range.
    for (float u : {0.f, 0.25f, 0.5f, 0.999f, 0x1.fffffep-1f, 0x1.fffffcp-1f}) {
      const auto [index, pmf] = t.sample(u);
      ASSERT_GE(index, 0);
      ASSERT_LT(index, t.size());
      EXPECT_EQ(pmf, t.pmf(index));
      EXPECT_GT(pmf, 0.f);
    }
  }
}

TEST(AliasTable, AllZeroIsUniformAndTinySharesAreNeverChosen) {
  AliasTable zero(std::vector<float>{0, 0, 0, 0});
  for (int i = 0; i < 4; ++i) EXPECT_EQ(zero.pmf(i), 0.25f);
  EXPECT_EQ(alias_frequencies(zero, 1 << 16), std::vector<double>(4, 0.25));
  // A share below float's range is a pmf of 0: never returned.
  AliasTable tiny(std::vector<float>{1e-45f, 1e38f, 1e38f});
  EXPECT_EQ(tiny.pmf(0), 0.f);
  EXPECT_EQ(alias_frequencies(tiny, 1 << 20)[0], 0.0);
  NR_EXPECT_THROW_MSG(AliasTable(std::vector<float>{1, -1}), InternalError, "negative");
}

TEST(Distribution2D, SamplesDensitiesAndInverse) {
  // 4 x 3 with a zero row and zeros inside rows.
  const int nu = 4, nv = 3;
  const std::vector<float> f = {1, 2,    0, 1,  //
                                0, 0,    0, 0,  //
                                5, 0.5f, 3, 0};
  Distribution2D d(f, nu, nv);
  EXPECT_NEAR(d.integral(), 12.5 / 12, 1e-6);
  // The density integrates to 1 and is f / integral.
  double integral = 0;
  for (int y = 0; y < nv; ++y) {
    for (int x = 0; x < nu; ++x) {
      Vec2f p((x + 0.5f) / nu, (y + 0.5f) / nv);
      EXPECT_NEAR(d.pdf(p), f[static_cast<size_t>(y * nu + x)] / d.integral(), 1e-5) << p;
      integral += d.pdf(p) / (nu * nv);
    }
  }
  EXPECT_NEAR(integral, 1.0, 1e-6);
  EXPECT_EQ(d.pdf({1.5f, 0.5f}), 0.f);
  for (float ux : u_grid(64)) {
    for (float uy : u_grid(64)) {
      auto s = d.sample({ux, uy});
      ASSERT_GE(s.p.x, 0.f);
      ASSERT_LT(s.p.x, 1.f);
      ASSERT_GE(s.p.y, 0.f);
      ASSERT_LT(s.p.y, 1.f);
      ASSERT_GT(s.pdf, 0.f);
      ASSERT_FLOAT_EQ(s.pdf, d.pdf(s.p));
      Vec2f back = d.invert(s.p);
      EXPECT_NEAR(back.x, ux, 1e-5) << Vec2f(ux, uy);
      EXPECT_NEAR(back.y, uy, 1e-5) << Vec2f(ux, uy);
    }
  }
  NR_EXPECT_THROW_MSG(Distribution2D(f, 5, 3), InternalError, "f.size()");
}

TEST(Distribution2D, AllZeroIsUniform) {
  const std::vector<float> f(6, 0.f);
  Distribution2D d(f, 3, 2);
  EXPECT_EQ(d.integral(), 0.0);
  for (float u : u_grid(16)) {
    auto s = d.sample({u, 1 - u});
    EXPECT_FLOAT_EQ(s.pdf, 1.f);
    EXPECT_NEAR(s.p.x, u, 1e-6f);
  }
}

}  // namespace
}  // namespace nrlab
