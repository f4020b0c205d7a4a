// The chi-square harness itself (tests/testing/chi2.h): the incomplete gamma function against
// closed forms and tables, pooling, and that it rejects samplers whose pdf is wrong.
#include <cmath>
#include <vector>

#include "core/sampling/warp.h"
#include "tests/testing/chi2.h"
#include "tests/testing/testing.h"

namespace nrlab::testing {
namespace {

TEST(Chi2Harness, IncompleteGammaMatchesClosedForms) {
  for (double x : {0.01, 0.5, 1.0, 3.0, 10.0, 40.0, 200.0}) {
    // Integer a: Q(k, x) = e^-x sum_{j<k} x^j / j! (the Poisson cdf).
    for (int k : {1, 2, 5, 20, 100}) {
      double sum = 0, term = 1;
      for (int j = 0; j < k; ++j) {
        sum += term;
        term *= x / (j + 1);
      }
      double q = std::exp(-x) * sum;
      EXPECT_NEAR(regularized_gamma_q(k, x), q, 1e-12 + 1e-10 * q) << "a " << k << " x " << x;
      EXPECT_NEAR(regularized_gamma_p(k, x) + regularized_gamma_q(k, x), 1.0, 1e-12);
    }
    // Half-integer a: Q(1/2, x) = erfc(sqrt x), and Q(a + 1, x) = Q(a, x) + x^a e^-x / Gamma(a +
    // 1).
    double q = std::erfc(std::sqrt(x));
    EXPECT_NEAR(regularized_gamma_q(0.5, x), q, 1e-12 + 1e-10 * q) << x;
    for (double a = 0.5; a < 30; a += 1) {
      q += std::exp(a * std::log(x) - x - std::lgamma(a + 1));
      EXPECT_NEAR(regularized_gamma_q(a + 1, x), q, 1e-12 + 1e-9 * q)
          << "a " << a + 1 << " x " << x;
    }
  }
  EXPECT_EQ(regularized_gamma_q(3, 0), 1.0);
  EXPECT_EQ(regularized_gamma_p(3, 0), 0.0);
}

TEST(Chi2Harness, PValuesMatchTables) {
  // Upper quantiles of the chi-square distribution (any statistics table).
  EXPECT_NEAR(chi2_p_value(3.841458820694124, 1), 0.05, 1e-10);
  EXPECT_NEAR(chi2_p_value(6.634896601021214, 1), 0.01, 1e-10);
  EXPECT_NEAR(chi2_p_value(9.21034037197618, 2), 0.01, 1e-10);
  EXPECT_NEAR(chi2_p_value(23.209251158954356, 10), 0.01, 1e-10);
  EXPECT_NEAR(chi2_p_value(135.80672317102676, 100), 0.01, 1e-10);
  EXPECT_NEAR(chi2_p_value(1000, 1000), 0.4940, 1e-3);
}

TEST(Chi2Harness, SidakCorrection) {
  EXPECT_NEAR(sidak_significance(0.01, 1), 0.01, 1e-16);
  double a = sidak_significance(0.01, 10);
  EXPECT_NEAR(1 - std::pow(1 - a, 10), 0.01, 1e-15);
  EXPECT_LT(a, 0.01 / 10 * 1.01);
}

TEST(Chi2Harness, PoolsSmallCellsAndRejectsImpossibleSamples) {
  Chi2Options opt;
  // Exact agreement: statistic 0, all 4 large cells plus one pool of the three small ones.
  std::vector<double> expected = {100, 100, 100, 100, 1, 2, 3};
  Chi2Result r = chi2_test_counts(expected, expected, opt);
  EXPECT_TRUE(r.passed) << r.message;
  EXPECT_EQ(r.dof, 4);
  EXPECT_EQ(r.statistic, 0);
  // The pool absorbs the next cell when the small ones add up to less than min_expected.
  std::vector<double> tiny = {100, 100, 100, 0.5, 1};
  EXPECT_EQ(chi2_test_counts(tiny, tiny, opt).dof, 2);
  // A gross excess in one cell fails, and the message names it.
  std::vector<double> observed = {100, 100, 200, 100, 1, 2, 3};
  r = chi2_test_counts(observed, expected, opt);
  EXPECT_FALSE(r.passed);
  EXPECT_NE(r.message.find("[cell 2: observed 200, expected 100.0]"), std::string::npos)
      << r.message;
  // Samples where the pdf is zero everywhere that they fell.
  r = chi2_test_counts(std::vector<double>{100, 100, 3}, std::vector<double>{100, 100, 0}, opt);
  EXPECT_FALSE(r.passed);
  EXPECT_NE(r.message.find("pdf integrates to 0"), std::string::npos) << r.message;
  // One usable cell tests nothing.
  EXPECT_FALSE(chi2_test_counts(std::vector<double>{10}, std::vector<double>{10}, opt).passed);
}

TEST(Chi2Harness, DetectsAWrongPdf) {
  Chi2Options opt;
  opt.sample_count = 200000;
  // Cosine-weighted samples claimed to be uniform over the hemisphere.
  Chi2Result r = chi2_test_directions(
      [](Pcg32& rng) -> std::optional<Vec3f> {
        return square_to_cosine_hemisphere({rng.next_float(), rng.next_float()});
      },
      [](const Vec3f& w) { return double(square_to_uniform_hemisphere_pdf(w)); }, opt);
  EXPECT_FALSE(r.passed);
  EXPECT_LT(r.p_value, 1e-12);
  EXPECT_NEAR(r.pdf_integral, 1.0, 1e-3);
  // Samples that are not unit vectors.
  r = chi2_test_directions([](Pcg32&) -> std::optional<Vec3f> { return Vec3f(0, 0, 2); },
                           [](const Vec3f&) { return double(kInv4Pi); }, opt);
  EXPECT_FALSE(r.passed);
  EXPECT_NE(r.message.find("outside the domain"), std::string::npos) << r.message;
  // A 2D sampler whose points leave the domain; failed samples are counted.
  int k = 0;
  r = chi2_test_2d(
      [&k](Pcg32& rng) -> std::optional<Vec2f> {
        if (++k % 2) return std::nullopt;
        return Vec2f(rng.next_float() * 1.5f, rng.next_float());
      },
      [](Vec2f) { return 1.0; }, {}, opt);
  EXPECT_FALSE(r.passed);
  EXPECT_EQ(r.failed_samples, opt.sample_count / 2);
}

}  // namespace
}  // namespace nrlab::testing
