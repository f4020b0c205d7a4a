// nrlab-test-labels: statistical
// Sample quality of every registered sampler: draws are uniform and dimensions independent
// (chi-square over many pixels), and the quasi-random samplers beat independent sampling in
// L2 star discrepancy (Warnock's formula). Fixed seeds make the outcome deterministic; the
// false-failure rates for fresh seeds are stated at each test.
#include <cmath>
#include <vector>

#include "core/config/config.h"
#include "core/sampling/sampler.h"
#include "tests/testing/chi2.h"
#include "tests/testing/testing.h"

namespace nrlab {
namespace {

std::unique_ptr<Sampler> make(const std::string& type, int spp, uint64_t seed) {
  return create_sampler(Config::parse(format("type: {}\nspp: {}\nseed: {}\n", type, spp, seed),
                                      "test.yaml", "sampler"));
}

/// Squared L2 star discrepancy of 2D points by Warnock's formula:
/// 1/9 - (1/2N) sum_i (1 - x_i^2)(1 - y_i^2) + (1/N^2) sum_ij (1 - max(x_i, x_j))(1 - max(y_i,
/// y_j)).
double l2_star_discrepancy2(const std::vector<Vec2f>& pts) {
  const double n = static_cast<double>(pts.size());
  double a = 0, b = 0;
  for (const Vec2f& p : pts) {
    a += (1 - sqr(double(p.x))) * (1 - sqr(double(p.y)));
    for (const Vec2f& q : pts)
      b += (1 - std::max(double(p.x), double(q.x))) * (1 - std::max(double(p.y), double(q.y)));
  }
  return 1.0 / 9 - a / (2 * n) + b / (n * n);
}

TEST(SamplerQuality, WarnockFormulaKnownValues) {
  // One point at the origin: D^2 = integral over [0,1]^2 of (1 - x y)^2 = 1 - 1/2 + 1/9.
  EXPECT_NEAR(l2_star_discrepancy2({{0, 0}}), 1 - 0.5 + 1.0 / 9, 1e-12);
  // One point at (1/2, 1/2): the integrand is (1 [x,y > 1/2] - x y)^2.
  // = 1/9 - 2 * (3/8)^2 + 1/4 = 1/9 - 9/32 + 1/4.
  EXPECT_NEAR(l2_star_discrepancy2({{0.5f, 0.5f}}), 1.0 / 9 - 9.0 / 32 + 0.25, 1e-12);
}

TEST(SamplerQuality, QuasiRandomSamplersHaveLowerDiscrepancy) {
  // Mean D^2 over 64 pixels of 64 samples, for the pixel position and the first 2D draw. For
  // independent uniform points E[D^2] = (1/4 - 1/9) / N; the quasi-random samplers must
  // reach less than half of that, which a sampler that lost its stratification would not.
  constexpr int kSpp = 64, kPixels = 64;
  const double random_expectation = (0.25 - 1.0 / 9) / kSpp;
  for (const auto& name : sampler_registry().names()) {
    auto s = make(name, kSpp, 11);
    double pixel_mean = 0, draw_mean = 0;
    std::vector<double> pixel_values;
    for (int px = 0; px < kPixels; ++px) {
      std::vector<Vec2f> pixel, draw;
      for (int i = 0; i < kSpp; ++i) {
        s->start_pixel_sample({px, 7}, i);
        pixel.push_back(s->get_pixel_2d());
        draw.push_back(s->get_2d());
      }
      double dp = l2_star_discrepancy2(pixel);
      pixel_values.push_back(dp);
      pixel_mean += dp / kPixels;
      draw_mean += l2_star_discrepancy2(draw) / kPixels;
    }
    if (name == "independent") {
      // The mean of 64 values: compare with its own standard error; 4 standard errors give
      // a false-failure rate of ~6e-5 (normal approximation).
      double var = 0;
      for (double v : pixel_values) var += sqr(v - pixel_mean) / (kPixels - 1);
      double se = std::sqrt(var / kPixels);
      EXPECT_NEAR(pixel_mean, random_expectation, 4 * se) << name;
      EXPECT_NEAR(draw_mean, random_expectation, 4 * se * 1.5) << name;
    } else {
      EXPECT_LT(pixel_mean, 0.5 * random_expectation) << name << " pixel";
      EXPECT_LT(draw_mean, 0.5 * random_expectation) << name << " first 2D draw";
    }
  }
}

TEST(SamplerQuality, DrawsAreUniformAndDimensionsIndependent) {
  // For every sampler, three pairs of dimensions over 256 pixels x 16 samples, each pair
  // chi-square tested against the uniform density on [0, 1]^2 (8 x 8 cells, 64 expected
  // per cell). Correlated dimensions (a shared permutation, a reused scramble) concentrate
  // the pairs and fail. Quasi-random points are more even than random ones, which only
  // lowers the statistic. Significance 0.01 Sidak-corrected over all pairs of all samplers.
  constexpr int kSpp = 16, kWidth = 16, kPixels = 256, kPairs = 3;
  const auto names = sampler_registry().names();
  for (const auto& name : names) {
    auto s = make(name, kSpp, 21);
    std::vector<std::vector<Vec2f>> pairs(kPairs);
    for (int p = 0; p < kPixels; ++p) {
      for (int i = 0; i < kSpp; ++i) {
        s->start_pixel_sample({p % kWidth, p / kWidth}, i);
        Vec2f pixel = s->get_pixel_2d();
        float a = s->get_1d(), b = s->get_1d();  // dimensions 2 and 3
        Vec2f c = s->get_2d();                   // dimensions 4 and 5
        pairs[0].push_back(pixel);
        pairs[1].push_back({a, b});
        pairs[2].push_back({pixel.x, c.y});
      }
    }
    for (int k = 0; k < kPairs; ++k) {
      testing::Chi2Options o;
      o.sample_count = kPixels * kSpp;
      o.bins_x = 8;
      o.bins_y = 8;
      o.quadrature = 1;
      o.test_count = kPairs * static_cast<int>(names.size());
      size_t next = 0;
      const auto& pts = pairs[static_cast<size_t>(k)];
      auto r = testing::chi2_test_2d([&](Pcg32&) -> std::optional<Vec2f> { return pts[next++]; },
                                     [](Vec2f) { return 1.0; }, {0, 1, 0, 1}, o);
      EXPECT_TRUE(r.passed) << name << " pair " << k << ": " << r.message;
    }
  }
}

}  // namespace
}  // namespace nrlab
