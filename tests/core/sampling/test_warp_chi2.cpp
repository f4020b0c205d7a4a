// nrlab-test-labels: statistical
// Chi-square goodness of fit of every warp against its pdf (tests/testing/chi2.h), 10^6
// samples each. Fixed seeds make the outcome deterministic; with fresh seeds, correct warps
// would fail this file with probability 0.01 (Sidak-corrected over its kTests tests).
#include <cmath>

#include "core/sampling/warp.h"
#include "tests/testing/chi2.h"
#include "tests/testing/testing.h"

namespace nrlab::testing {
namespace {

constexpr int kTests = 9;
constexpr double kPiD = 3.14159265358979323846;

Chi2Options options(uint64_t seed) {
  Chi2Options o;
  o.seed = seed;
  o.test_count = kTests;
  return o;
}

/// Options for 2D domains: bin counts that differ in x and y keep curved and diagonal
/// boundaries away from sub-cell midpoints, and finer quadrature resolves them.
Chi2Options options_2d(uint64_t seed) {
  Chi2Options o = options(seed);
  o.bins_x = 24;
  o.bins_y = 17;
  o.quadrature = 32;
  return o;
}

Vec2f uniform_2d(Pcg32& rng) {
  float x = rng.next_float();
  return {x, rng.next_float()};
}

void expect_passes(const Chi2Result& r, const char* what) {
  EXPECT_TRUE(r.passed) << what << ": " << r.message;
  EXPECT_EQ(r.failed_samples, 0) << what;
  // The quadrature of the pdf over the whole domain; its error is far below this.
  EXPECT_NEAR(r.pdf_integral, 1.0, 1e-3) << what;
}

TEST(WarpChi2, ConcentricDisk) {
  expect_passes(chi2_test_2d(
                    [](Pcg32& rng) -> std::optional<Vec2f> {
                      return square_to_uniform_disk_concentric(uniform_2d(rng));
                    },
                    [](Vec2f p) { return double(square_to_uniform_disk_concentric_pdf(p)); },
                    {-1, 1, -1, 1}, options_2d(1)),
                "concentric disk");
}

TEST(WarpChi2, UniformHemisphere) {
  expect_passes(
      chi2_test_directions(
          [](Pcg32& rng) -> std::optional<Vec3f> {
            return square_to_uniform_hemisphere(uniform_2d(rng));
          },
          [](const Vec3f& w) { return double(square_to_uniform_hemisphere_pdf(w)); }, options(2)),
      "uniform hemisphere");
}

TEST(WarpChi2, CosineHemisphere) {
  expect_passes(
      chi2_test_directions(
          [](Pcg32& rng) -> std::optional<Vec3f> {
            return square_to_cosine_hemisphere(uniform_2d(rng));
          },
          [](const Vec3f& w) { return double(square_to_cosine_hemisphere_pdf(w)); }, options(3)),
      "cosine hemisphere");
}

TEST(WarpChi2, UniformSphere) {
  expect_passes(
      chi2_test_directions(
          [](Pcg32& rng) -> std::optional<Vec3f> {
            return square_to_uniform_sphere(uniform_2d(rng));
          },
          [](const Vec3f& w) { return double(square_to_uniform_sphere_pdf(w)); }, options(4)),
      "uniform sphere");
}

TEST(WarpChi2, UniformCones) {
  // Cone angles on quadrature sub-cell edges (multiples of pi / (16 * 16) for 16 theta bins
  // of 16 sub-cells), so the midpoint rule integrates the rim discontinuity exactly.
  for (int k : {40, 200}) {
    auto c = static_cast<float>(std::cos(k * kPiD / 256));
    expect_passes(chi2_test_directions(
                      [c](Pcg32& rng) -> std::optional<Vec3f> {
                        return square_to_uniform_cone(uniform_2d(rng), c);
                      },
                      [c](const Vec3f& w) { return double(square_to_uniform_cone_pdf(w, c)); },
                      options(5 + static_cast<uint64_t>(k))),
                  "cone");
  }
}

TEST(WarpChi2, NarrowConeInItsOwnParameterization) {
  // A 2-degree cone is smaller than one theta bin, so test it in the coordinates
  // s = (1 - cos theta) / (1 - cos theta_max), t = phi / 2 pi, where the solid angle
  // element is 2 pi (1 - cos theta_max) ds dt.
  const auto c = static_cast<float>(std::cos(2 * kPiD / 180));
  const double one_minus_c = 1.0 - c;
  auto to_st = [=](const Vec3f& w) {
    double s = (sqr(double(w.x)) + sqr(double(w.y))) / (1 + double(w.z)) / one_minus_c;
    double t = std::atan2(double(w.y), double(w.x)) / (2 * kPiD);
    return Vec2f(static_cast<float>(s), static_cast<float>(t < 0 ? t + 1 : t));
  };
  auto from_st = [=](Vec2f st) {
    double a = st.x * one_minus_c, r = std::sqrt(a * (2 - a)), phi = 2 * kPiD * st.y;
    return Vec3f(static_cast<float>(r * std::cos(phi)), static_cast<float>(r * std::sin(phi)),
                 static_cast<float>(1 - a));
  };
  Chi2Options o = options(7);
  o.bins_x = 20;
  o.bins_y = 20;
  expect_passes(chi2_test_2d(
                    [&](Pcg32& rng) -> std::optional<Vec2f> {
                      return to_st(square_to_uniform_cone(uniform_2d(rng), c));
                    },
                    [&](Vec2f st) {
                      return square_to_uniform_cone_pdf(from_st(st), c) * 2 * kPiD * one_minus_c;
                    },
                    {0, 1, 0, 1}, o),
                "narrow cone");
}

TEST(WarpChi2, Triangle) {
  expect_passes(chi2_test_2d(
                    [](Pcg32& rng) -> std::optional<Vec2f> {
                      return square_to_uniform_triangle(uniform_2d(rng));
                    },
                    [](Vec2f b) { return double(square_to_uniform_triangle_pdf(b)); }, {0, 1, 0, 1},
                    options_2d(8)),
                "triangle");
}

TEST(WarpChi2, SphericalFibonacciPointsAreUniform) {
  // Random points of a large set are (nearly) uniform directions.
  constexpr int kPoints = 1 << 20;
  expect_passes(chi2_test_directions(
                    [](Pcg32& rng) -> std::optional<Vec3f> {
                      return spherical_fibonacci_point(static_cast<int>(rng.uniform_u32(kPoints)),
                                                       kPoints);
                    },
                    [](const Vec3f&) { return double(kInv4Pi); }, options(9)),
                "spherical Fibonacci");
}

}  // namespace
}  // namespace nrlab::testing
