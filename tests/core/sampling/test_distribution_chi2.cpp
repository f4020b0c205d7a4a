// nrlab-test-labels: statistical
// Histograms of Distribution1D/2D samples against their functions (chi-square, 10^6 samples).
// Fixed seeds make the outcome deterministic; with fresh seeds, correct code would fail this
// file with probability 0.01 (Sidak-corrected over its kTests tests).
#include <vector>

#include "core/sampling/distribution.h"
#include "tests/testing/chi2.h"
#include "tests/testing/testing.h"

namespace nrlab::testing {
namespace {

constexpr int kTests = 4;

Chi2Options options(uint64_t seed) {
  Chi2Options o;
  o.seed = seed;
  o.test_count = kTests;
  return o;
}

const std::vector<float> kFunction = {0.5f, 2, 0, 7, 1, 0.05f, 0, 3, 4, 0.2f};

TEST(DistributionChi2, ContinuousSamplesFollowTheFunction) {
  // Four bins per piece: checks both the choice of piece and uniformity inside it.
  Distribution1D d(kFunction, -2, 3);
  const int n = d.size(), bins = 4 * n;
  Chi2Options o = options(1);
  std::vector<double> observed(static_cast<size_t>(bins), 0.0),
      expected(static_cast<size_t>(bins), 0.0);
  Pcg32 rng(o.seed, 1);
  for (int64_t s = 0; s < o.sample_count; ++s) {
    float x = d.sample_continuous(rng.next_float()).x;
    int b = std::min(static_cast<int>((x + 2) / 5 * static_cast<float>(bins)), bins - 1);
    observed[static_cast<size_t>(b)] += 1;
  }
  for (int b = 0; b < bins; ++b)
    expected[static_cast<size_t>(b)] = static_cast<double>(o.sample_count) *
                                       kFunction[static_cast<size_t>(b / 4)] /
                                       (4 * d.integral() / 0.5);  // piece width 0.5
  Chi2Result r = chi2_test_counts(observed, expected, o);
  EXPECT_TRUE(r.passed) << r.message;
}

/// Histogram of the indices `pick(u)` returns against kFunction's normalized values.
template <class F>
void expect_discrete_samples_follow_the_function(uint64_t seed, const F& pick) {
  Chi2Options o = options(seed);
  std::vector<double> observed(kFunction.size(), 0.0), expected(kFunction.size(), 0.0);
  Pcg32 rng(o.seed, seed);
  for (int64_t s = 0; s < o.sample_count; ++s)
    observed[static_cast<size_t>(pick(rng.next_float()))] += 1;
  double sum = 0;
  for (float v : kFunction) sum += v;
  for (size_t i = 0; i < kFunction.size(); ++i)
    expected[i] = static_cast<double>(o.sample_count) * kFunction[i] / sum;
  Chi2Result r = chi2_test_counts(observed, expected, o);
  EXPECT_TRUE(r.passed) << r.message;
}

TEST(DistributionChi2, DiscreteSamplesFollowTheFunction) {
  Distribution1D d(kFunction);
  expect_discrete_samples_follow_the_function(2, [&](float u) { return d.sample_discrete(u).index; });
}

TEST(DistributionChi2, AliasTableSamplesFollowTheWeights) {
  AliasTable t(kFunction);
  expect_discrete_samples_follow_the_function(4, [&](float u) { return t.sample(u).first; });
}

TEST(DistributionChi2, TwoDimensionalSamplesFollowTheFunction) {
  // A 16 x 8 table with zeros and a wide dynamic range, histogrammed at twice its resolution.
  const int nu = 16, nv = 8;
  std::vector<float> f;
  for (int y = 0; y < nv; ++y)
    for (int x = 0; x < nu; ++x)
      f.push_back((x * 7 + y * 3) % 5 == 0 ? 0.f : 0.1f + static_cast<float>((x * x + 3 * y) % 11));
  Distribution2D d(f, nu, nv);
  Chi2Options o = options(3);
  o.bins_x = 2 * nu;
  o.bins_y = 2 * nv;
  o.quadrature = 4;
  Chi2Result r = chi2_test_2d(
      [&](Pcg32& rng) -> std::optional<Vec2f> {
        float ux = rng.next_float();
        return d.sample({ux, rng.next_float()}).p;
      },
      [&](Vec2f p) { return double(d.pdf(p)); }, {0, 1, 0, 1}, o);
  EXPECT_TRUE(r.passed) << r.message;
  EXPECT_NEAR(r.pdf_integral, 1.0, 1e-5);
}

}  // namespace
}  // namespace nrlab::testing
