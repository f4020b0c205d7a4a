#include "tests/testing/chi2.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <numeric>
#include <vector>

#include "core/base/check.h"
#include "core/base/format.h"
#include "core/math/common.h"

namespace nrlab::testing {

double sidak_significance(double alpha, int test_count) {
  NR_CHECK(test_count, >=, 1);
  // expm1/log1p: 1 - (1 - alpha)^(1/n) cancels badly for small alpha.
  return -std::expm1(std::log1p(-alpha) / test_count);
}

namespace {

/// Relative accuracy at which the series and the continued fraction stop.
constexpr double kGammaEpsilon = 1e-15;
/// Stands in for 0 in Lentz's algorithm, which divides by partial results.
constexpr double kTiny = 1e-300;
constexpr int kMaxIterations = 100000;

/// x^a e^-x / Gamma(a), the common factor of both incomplete gamma expansions.
double gamma_prefactor(double a, double x) {
  return std::exp(a * std::log(x) - x - std::lgamma(a));
}

/// P(a, x) by its power series, for x < a + 1 where it converges fast.
double gamma_p_series(double a, double x) {
  double term = 1 / a, sum = term;
  for (int n = 1; n < kMaxIterations; ++n) {
    term *= x / (a + n);
    sum += term;
    if (std::abs(term) < std::abs(sum) * kGammaEpsilon) break;
  }
  return sum * gamma_prefactor(a, x);
}

/// Q(a, x) by its continued fraction (modified Lentz), for x >= a + 1.
double gamma_q_fraction(double a, double x) {
  double b = x + 1 - a, c = 1 / kTiny, d = 1 / b, h = d;
  for (int i = 1; i < kMaxIterations; ++i) {
    double an = -i * (i - a);
    b += 2;
    d = an * d + b;
    if (std::abs(d) < kTiny) d = kTiny;
    c = b + an / c;
    if (std::abs(c) < kTiny) c = kTiny;
    d = 1 / d;
    double delta = d * c;
    h *= delta;
    if (std::abs(delta - 1) < kGammaEpsilon) break;
  }
  return h * gamma_prefactor(a, x);
}

}  // namespace

double regularized_gamma_p(double a, double x) {
  NR_CHECK(a, >, 0.0);
  if (x <= 0) return 0;
  return x < a + 1 ? gamma_p_series(a, x) : 1 - gamma_q_fraction(a, x);
}

double regularized_gamma_q(double a, double x) {
  NR_CHECK(a, >, 0.0);
  if (x <= 0) return 1;
  return x < a + 1 ? 1 - gamma_p_series(a, x) : gamma_q_fraction(a, x);
}

double chi2_p_value(double statistic, int dof) {
  NR_CHECK(dof, >=, 1);
  return regularized_gamma_q(0.5 * dof, 0.5 * statistic);
}

Chi2Result chi2_test_counts(std::span<const double> observed, std::span<const double> expected,
                            const Chi2Options& options) {
  NR_CHECK(observed.size(), ==, expected.size());
  Chi2Result r;
  r.alpha = sidak_significance(options.significance, options.test_count);

  // Visit cells from the smallest expected count up, so the pooled ones come first.
  std::vector<size_t> order(expected.size());
  std::iota(order.begin(), order.end(), size_t{0});
  std::stable_sort(order.begin(), order.end(),
                   [&](size_t a, size_t b) { return expected[a] < expected[b]; });

  // Sum the statistic; small cells go into one pool until it expects min_expected.
  double pool_observed = 0, pool_expected = 0, zero_observed = 0, total = 0;
  int terms = 0;
  for (size_t i : order) {
    double o = observed[i], e = expected[i];
    total += o;
    if (e == 0) {
      zero_observed += o;
    } else if (e < options.min_expected ||
               (pool_expected > 0 && pool_expected < options.min_expected)) {
      pool_observed += o;
      pool_expected += e;
    } else {
      r.statistic += sqr(o - e) / e;
      ++terms;
    }
  }
  if (zero_observed > options.zero_cell_tolerance * total) {
    r.message = format("{} samples fell in cells where the pdf integrates to 0", zero_observed);
    return r;
  }
  if (pool_expected > 0) {
    r.statistic += sqr(pool_observed - pool_expected) / pool_expected;
    ++terms;
  }
  r.dof = terms - 1;
  if (r.dof < 1) {
    r.message = "fewer than two usable cells: draw more samples or use coarser bins";
    return r;
  }

  // Accept when the statistic is not improbably large.
  r.p_value = chi2_p_value(r.statistic, r.dof);
  r.passed = r.p_value >= r.alpha;
  if (!r.passed) {
    r.message = format("chi-square statistic {:.1f} with {} dof: p-value {:.3e} < {:.3e}.",
                       r.statistic, r.dof, r.p_value, r.alpha);
    // Name the cells that contribute most, to show where the sampler and pdf disagree.
    std::vector<size_t> worst(order);
    auto contribution = [&](size_t i) {
      return expected[i] > 0 ? sqr(observed[i] - expected[i]) / expected[i]
                             : (observed[i] > 0 ? kInfinity : 0.0);
    };
    std::sort(worst.begin(), worst.end(),
              [&](size_t a, size_t b) { return contribution(a) > contribution(b); });
    r.message += " Worst cells:";
    for (size_t k = 0; k < std::min<size_t>(5, worst.size()); ++k)
      r.message += format(" [cell {}: observed {}, expected {:.1f}]", worst[k], observed[worst[k]],
                          expected[worst[k]]);
  }
  return r;
}

namespace {

/// Stream of the generator handed to samplers (any fixed value).
constexpr uint64_t kChi2Stream = 0x6368693273716172ull;

/// Finishes a histogram test: runs the counts test and adds the sampling problems found.
Chi2Result finish(const std::vector<double>& observed, const std::vector<double>& expected,
                  int64_t failed, int64_t invalid, const std::string& first_invalid,
                  const Chi2Options& options) {
  Chi2Result r = chi2_test_counts(observed, expected, options);
  r.failed_samples = failed;
  r.pdf_integral = std::accumulate(expected.begin(), expected.end(), 0.0) /
                   static_cast<double>(options.sample_count);
  if (invalid > 0) {
    r.passed = false;
    r.message = format("{} samples outside the domain or not finite (first: {}). {}", invalid,
                       first_invalid, r.message);
  }
  return r;
}

}  // namespace

Chi2Result chi2_test_directions(const DirectionSampler& sample, const DirectionPdf& pdf,
                                const Chi2Options& options) {
  const int nt = options.bins_x, np = options.bins_y, q = options.quadrature;
  NR_CHECK(nt, >=, 1);
  NR_CHECK(np, >=, 1);
  NR_CHECK(q, >=, 1);
  const double kPiD = 3.14159265358979323846;

  // Histogram of the samples in (theta, phi).
  std::vector<double> observed(static_cast<size_t>(nt) * static_cast<size_t>(np), 0.0);
  int64_t failed = 0, invalid = 0;
  std::string first_invalid;
  Pcg32 rng(options.seed, kChi2Stream);
  for (int64_t s = 0; s < options.sample_count; ++s) {
    std::optional<Vec3f> w = sample(rng);
    if (!w) {
      ++failed;
      continue;
    }
    // Unit length up to float round-off of the sampler's arithmetic.
    if (!is_finite(*w) || std::abs(length(Vec3d(*w)) - 1) > 1e-4) {
      if (invalid++ == 0) first_invalid = w->to_string();
      continue;
    }
    double theta = std::acos(clamp(static_cast<double>(w->z), -1.0, 1.0));
    double phi = std::atan2(static_cast<double>(w->y), static_cast<double>(w->x));
    if (phi < 0) phi += 2 * kPiD;
    int it = std::min(static_cast<int>(theta / kPiD * nt), nt - 1);
    int ip = std::min(static_cast<int>(phi / (2 * kPiD) * np), np - 1);
    observed[static_cast<size_t>(it) * static_cast<size_t>(np) + static_cast<size_t>(ip)] += 1;
  }

  // Expected counts: the pdf times sin(theta) integrated over each cell by the midpoint rule,
  // refined where it is not accurate enough when options.adaptive_tolerance > 0.
  const double n_samples = static_cast<double>(options.sample_count);
  // Midpoint rule with k x k sub-cells over [t0, t0 + ht] x [p0, p0 + hp], in expected counts.
  auto midpoint = [&](double t0, double ht, double p0, double hp, int k) {
    const double dt = ht / k, dp = hp / k;
    double sum = 0;
    for (int a = 0; a < k; ++a) {
      const double theta = t0 + (a + 0.5) * dt;
      const double sin_t = std::sin(theta), cos_t = std::cos(theta);
      for (int b = 0; b < k; ++b) {
        const double phi = p0 + (b + 0.5) * dp;
        Vec3f w(static_cast<float>(sin_t * std::cos(phi)),
                static_cast<float>(sin_t * std::sin(phi)), static_cast<float>(cos_t));
        sum += pdf(w) * sin_t;
      }
    }
    return sum * dt * dp * n_samples;
  };
  // Recursive refinement: accept the finer rule once it agrees with the coarser one to a
  // fraction of the Poisson noise sqrt(count) (at least of one count's).
  std::function<double(double, double, double, double, int)> cell_count =
      [&](double t0, double ht, double p0, double hp, int depth) {
        const double fine = midpoint(t0, ht, p0, hp, q);
        if (options.adaptive_tolerance <= 0) return fine;
        const double coarse = midpoint(t0, ht, p0, hp, std::max(1, q / 2));
        const double tolerance = options.adaptive_tolerance * std::sqrt(std::max(fine, 1.0));
        if (depth >= options.max_refinement || std::abs(fine - coarse) <= tolerance) return fine;
        const double t_half = ht / 2, p_half = hp / 2;
        return cell_count(t0, t_half, p0, p_half, depth + 1) +
               cell_count(t0 + t_half, t_half, p0, p_half, depth + 1) +
               cell_count(t0, t_half, p0 + p_half, p_half, depth + 1) +
               cell_count(t0 + t_half, t_half, p0 + p_half, p_half, depth + 1);
      };
  std::vector<double> expected(observed.size(), 0.0);
  const double bt = kPiD / nt, bp = 2 * kPiD / np;
  for (int it = 0; it < nt; ++it)
    for (int ip = 0; ip < np; ++ip)
      expected[static_cast<size_t>(it) * static_cast<size_t>(np) + static_cast<size_t>(ip)] =
          cell_count(it * bt, bt, ip * bp, bp, 0);
  return finish(observed, expected, failed, invalid, first_invalid, options);
}

Chi2Result chi2_test_2d(const PointSampler2D& sample, const PointPdf2D& pdf,
                        const Chi2Domain2D& domain, const Chi2Options& options) {
  const int nx = options.bins_x, ny = options.bins_y, q = options.quadrature;
  NR_CHECK(nx, >=, 1);
  NR_CHECK(ny, >=, 1);
  NR_CHECK(q, >=, 1);
  NR_CHECK(domain.x1, >, domain.x0);
  NR_CHECK(domain.y1, >, domain.y0);
  const double wx = domain.x1 - domain.x0, wy = domain.y1 - domain.y0;

  // Histogram of the samples.
  std::vector<double> observed(static_cast<size_t>(nx) * static_cast<size_t>(ny), 0.0);
  int64_t failed = 0, invalid = 0;
  std::string first_invalid;
  Pcg32 rng(options.seed, kChi2Stream);
  for (int64_t s = 0; s < options.sample_count; ++s) {
    std::optional<Vec2f> p = sample(rng);
    if (!p) {
      ++failed;
      continue;
    }
    double tx = (p->x - domain.x0) / wx, ty = (p->y - domain.y0) / wy;
    if (!is_finite(*p) || tx < 0 || tx > 1 || ty < 0 || ty > 1) {
      if (invalid++ == 0) first_invalid = p->to_string();
      continue;
    }
    int ix = std::min(static_cast<int>(tx * nx), nx - 1);
    int iy = std::min(static_cast<int>(ty * ny), ny - 1);
    observed[static_cast<size_t>(iy) * static_cast<size_t>(nx) + static_cast<size_t>(ix)] += 1;
  }

  // Expected counts by the midpoint rule.
  std::vector<double> expected(observed.size(), 0.0);
  const double dx = wx / (nx * q), dy = wy / (ny * q);
  for (int iy = 0; iy < ny; ++iy) {
    for (int ix = 0; ix < nx; ++ix) {
      double sum = 0;
      for (int a = 0; a < q; ++a) {
        double y = domain.y0 + (iy * q + a + 0.5) * dy;
        for (int b = 0; b < q; ++b) {
          double x = domain.x0 + (ix * q + b + 0.5) * dx;
          sum += pdf(Vec2f(static_cast<float>(x), static_cast<float>(y)));
        }
      }
      expected[static_cast<size_t>(iy) * static_cast<size_t>(nx) + static_cast<size_t>(ix)] =
          sum * dx * dy * static_cast<double>(options.sample_count);
    }
  }
  return finish(observed, expected, failed, invalid, first_invalid, options);
}

}  // namespace nrlab::testing
