// Chi-square goodness-of-fit tests for samplers (the method of Mitsuba's chi2.py and pbrt-v4's
// bsdfs_test.cpp): draw many samples, histogram them, compare with the counts the claimed pdf
// predicts (integrated over each cell by quadrature), pool cells with small expected counts,
// and reject when the p-value is below a significance level corrected for the number of
// tests (Sidak). Reused by the warp, distribution, BSDF and light tests.
//
// A sampler may fail (return nullopt), as a BSDF does for absorbed directions: failures are
// counted and left out of the histogram, so the expected counts come from the pdf alone and a
// pdf that integrates to less than 1 must be matched by that many failures.
#pragma once

#include <cstdint>
#include <functional>
#include <optional>
#include <span>
#include <string>

#include "core/math/vector.h"
#include "core/sampling/pcg32.h"

namespace nrlab::testing {

struct Chi2Options {
  int64_t sample_count = 1'000'000;
  uint64_t seed = 1;        ///< PCG32 seed of the generator handed to the sampler
  int bins_x = 16;          ///< theta bins over [0, pi] for directions; x bins in 2D
  int bins_y = 32;          ///< phi bins over [0, 2 pi) for directions; y bins in 2D
  int quadrature = 16;      ///< midpoint-rule sub-cells per bin side for expected counts
  double min_expected = 5;  ///< cells expecting fewer samples are pooled
  /// Fraction of the samples allowed in cells where the pdf integrates to 0 (pbrt-v4's
  /// threshold): a sample exactly on the support's boundary (z = 0 of a hemisphere) is
  /// binned on the far side of a bin edge. More than this fails the test.
  double zero_cell_tolerance = 1e-5;
  double significance = 0.01;
  int test_count = 1;  ///< tests sharing the significance level (Sidak correction)
  /// Directions only: refine the quadrature of a cell (2 x 2 split, recursively, at most
  /// max_refinement times) while its midpoint rules with quadrature / 2 and quadrature
  /// sub-cells disagree by more than adaptive_tolerance x sqrt(expected count), i.e. a fraction
  /// of the count's Poisson noise. For pdfs with features far narrower than a bin (BSDF lobes
  /// at grazing incidence, refraction lobes) whose fixed-grid quadrature is biased by more than
  /// the noise. 0 turns refinement off (the default).
  double adaptive_tolerance = 0;
  int max_refinement = 6;
};

struct Chi2Result {
  bool passed = false;
  double statistic = 0;
  int dof = 0;
  double p_value = 0;
  double alpha = 0;            ///< the corrected per-test significance level
  int64_t failed_samples = 0;  ///< samples for which the sampler returned nullopt
  double pdf_integral = 0;     ///< the pdf integrated over the whole domain by quadrature
  std::string message;         ///< what went wrong, with the worst cells; empty on success
};

/// Per-test significance 1 - (1 - alpha)^(1 / test_count): with it, the probability that any
/// of test_count independent tests of correct code fails is exactly alpha.
double sidak_significance(double alpha, int test_count);

/// Regularized lower and upper incomplete gamma functions P(a, x) and Q(a, x) = 1 - P(a, x):
/// series for x < a + 1, Lentz's continued fraction otherwise (relative accuracy ~1e-14).
double regularized_gamma_p(double a, double x);
double regularized_gamma_q(double a, double x);

/// P(X >= statistic) for X chi-square distributed with `dof` degrees of freedom.
double chi2_p_value(double statistic, int dof);

/// The test on a histogram: observed[i] samples in cell i where expected[i] were predicted.
/// Cells are sorted by expected count and the smallest pooled until the pool expects at
/// least options.min_expected. Observations in cells that expect nothing are left out, and
/// fail the test when they exceed options.zero_cell_tolerance of the observations.
Chi2Result chi2_test_counts(std::span<const double> observed, std::span<const double> expected,
                            const Chi2Options& options);

/// Draws a direction (a unit vector; the generator may be used any number of times).
using DirectionSampler = std::function<std::optional<Vec3f>(Pcg32& rng)>;
/// The density per unit solid angle the sampler claims.
using DirectionPdf = std::function<double(const Vec3f& w)>;

/// Chi-square test of a direction sampler over the whole sphere, binned in (theta, phi) with
/// theta measured from +z and phi from +x towards +y.
Chi2Result chi2_test_directions(const DirectionSampler& sample, const DirectionPdf& pdf,
                                const Chi2Options& options = {});

/// A rectangle [x0, x1] x [y0, y1] for 2D tests.
struct Chi2Domain2D {
  double x0 = 0, x1 = 1, y0 = 0, y1 = 1;
};
using PointSampler2D = std::function<std::optional<Vec2f>(Pcg32& rng)>;
/// The density per unit area of the rectangle.
using PointPdf2D = std::function<double(Vec2f p)>;

/// Chi-square test of a sampler of points in a rectangle (a disk in [-1, 1]^2, barycentrics
/// in [0, 1]^2, a remapped parameterization).
Chi2Result chi2_test_2d(const PointSampler2D& sample, const PointPdf2D& pdf,
                        const Chi2Domain2D& domain = {}, const Chi2Options& options = {});

}  // namespace nrlab::testing
