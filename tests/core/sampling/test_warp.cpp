// Warps: pdfs integrate to 1 (midpoint quadrature with its error bound), inverses round-trip
// on a grid that includes u = 0 and u = 1 - 2^-24, samples lie in their domains.
#include <cmath>
#include <functional>
#include <string>
#include <vector>

#include "core/sampling/pcg32.h"
#include "core/sampling/warp.h"
#include "tests/testing/testing.h"

namespace nrlab {
namespace {

constexpr double kPiD = 3.14159265358979323846;
/// The largest u a sampler produces.
constexpr float kLastU = 1 - 0x1p-24f;
/// Tolerance of the round trips (float round-off of trigonometric functions is ~1e-7).
constexpr float kRoundTrip = 1e-5f;
/// Slack on integrals for float evaluation of pdfs and directions (relative ~1e-7 per term,
/// accumulated in double).
constexpr double kFloatSlack = 1e-6;

/// Grid coordinates k / 64 for k < 64, plus the largest sample 1 - 2^-24.
std::vector<float> grid() {
  std::vector<float> g;
  for (int k = 0; k < 64; ++k) g.push_back(static_cast<float>(k) / 64);
  g.push_back(kLastU);
  return g;
}

/// A direction warp whose pdf depends on theta only, with what the tests need to know.
struct DirectionWarp {
  std::string name;
  std::function<Vec3f(Vec2f)> sample;
  std::function<Vec2f(const Vec3f&)> inverse;
  std::function<float(const Vec3f&)> pdf;
  double theta_max;        ///< the domain is theta in [0, theta_max]
  double g2_max;           ///< max |g''| of g(theta) = 2 pi pdf(theta) sin(theta)
  bool pole_at_u0;         ///< u.x = 0 maps to the pole, where u.y is lost
  int theta_cells = 1024;  ///< quadrature cells over [0, theta_max]
};

std::vector<DirectionWarp> direction_warps() {
  std::vector<DirectionWarp> w;
  w.push_back({"uniform_hemisphere", square_to_uniform_hemisphere, uniform_hemisphere_to_square,
               square_to_uniform_hemisphere_pdf, kPiD / 2, 1.0, false});
  w.push_back({"cosine_hemisphere", square_to_cosine_hemisphere, cosine_hemisphere_to_square,
               square_to_cosine_hemisphere_pdf, kPiD / 2, 4.0, false});
  w.push_back({"uniform_sphere", square_to_uniform_sphere, uniform_sphere_to_square,
               square_to_uniform_sphere_pdf, kPiD, 0.5, true});
  for (float c : {0.95f, 0.5f, 0.f, -0.7f, 0.99995f}) {
    DirectionWarp cone{format("uniform_cone({})", c),
                       [c](Vec2f u) { return square_to_uniform_cone(u, c); },
                       [c](const Vec3f& d) { return uniform_cone_to_square(d, c); },
                       [c](const Vec3f& d) { return square_to_uniform_cone_pdf(d, c); },
                       std::acos(static_cast<double>(c)),
                       1.0 / (1.0 - c),
                       true};
    // Narrow cone: cells finer than float resolution of z near 1 would make the inside test
    // at the rim flip with round-off.
    if (c > 0.999f) cone.theta_cells = 100;
    w.push_back(cone);
  }
  return w;
}

Vec3f direction(double theta, double phi) {
  return {static_cast<float>(std::sin(theta) * std::cos(phi)),
          static_cast<float>(std::sin(theta) * std::sin(phi)), static_cast<float>(std::cos(theta))};
}

TEST(Warp, DirectionPdfsIntegrateToOneAndVanishOutside) {
  for (const auto& w : direction_warps()) {
    // Midpoint rule in theta (the pdfs do not depend on phi, so a few phi cells are exact):
    // error <= theta_max h^2 / 24 max|g''|.
    const int nt = w.theta_cells, np = 8;
    const double h = w.theta_max / nt;
    double integral = 0;
    for (int i = 0; i < nt; ++i) {
      double theta = (i + 0.5) * h;
      for (int j = 0; j < np; ++j)
        integral += w.pdf(direction(theta, (j + 0.5) * 2 * kPiD / np)) * std::sin(theta) * h *
                    (2 * kPiD / np);
    }
    double bound = w.theta_max * h * h / 24 * w.g2_max;
    EXPECT_NEAR(integral, 1.0, bound + kFloatSlack) << w.name;
    // Outside the domain (cell midpoints beyond theta_max) the pdf is 0.
    if (w.theta_max < kPiD) {
      for (int i = 0; i < 256; ++i) {
        double theta = w.theta_max + (i + 0.5) * (kPiD - w.theta_max) / 256;
        EXPECT_EQ(w.pdf(direction(theta, 0.3 * i)), 0.f) << w.name << " theta " << theta;
      }
    }
  }
}

TEST(Warp, DirectionInversesRoundTripOnTheGrid) {
  for (const auto& w : direction_warps()) {
    for (float ux : grid()) {
      for (float uy : grid()) {
        Vec2f u(ux, uy);
        Vec3f d = w.sample(u);
        // A unit vector inside the domain.
        ASSERT_NEAR(length(d), 1.f, 1e-6f) << w.name << " u " << u;
        // (The cosine density is 0 on the rim, which the square's edges reach.)
        bool rim = w.name == "cosine_hemisphere" && d.z == 0;
        ASSERT_TRUE(w.pdf(d) > 0 || rim) << w.name << " u " << u << " -> " << d;
        Vec2f back = w.inverse(d);
        ASSERT_GE(back.x, 0.f);
        ASSERT_LT(back.x, 1.f);
        ASSERT_GE(back.y, 0.f);
        ASSERT_LT(back.y, 1.f);
        EXPECT_NEAR(back.x, u.x, kRoundTrip) << w.name << " u " << u;
        // At the pole the azimuth is not recoverable (the inverse reports 0).
        if (!(w.pole_at_u0 && ux == 0))
          EXPECT_NEAR(back.y, u.y, kRoundTrip) << w.name << " u " << u;
        else
          EXPECT_EQ(back.y, 0.f) << w.name;
      }
    }
  }
}

TEST(Warp, DirectionSampleOfInverseIsIdentity) {
  Pcg32 rng(17, 3);
  for (const auto& w : direction_warps()) {
    for (int k = 0; k < 20000; ++k) {
      // A random direction of the domain: for the cones through the warp itself, for the
      // others a uniform direction folded into the hemisphere where needed.
      Vec3f d = square_to_uniform_sphere({rng.next_float(), rng.next_float()});
      if (w.theta_max < kPiD)
        d = w.theta_max == kPiD / 2 ? Vec3f(d.x, d.y, std::abs(d.z))
                                    : w.sample({rng.next_float(), rng.next_float()});
      Vec3f again = w.sample(w.inverse(d));
      // The cosine warp goes through the disk: z = sqrt(1 - r^2) has dz = r dr / z, so an
      // error of ~1e-7 in r grows near the horizon.
      float z_tol =
          kRoundTrip + (w.name == "cosine_hemisphere" ? 4e-7f / std::max(d.z, 1e-6f) : 0.f);
      EXPECT_NEAR(again.x, d.x, kRoundTrip) << w.name << " " << d;
      EXPECT_NEAR(again.y, d.y, kRoundTrip) << w.name << " " << d;
      EXPECT_NEAR(again.z, d.z, z_tol) << w.name << " " << d;
    }
  }
}

TEST(Warp, AzimuthSeamIsKeptApart) {
  // u.y just below 1 stays just below 1 (its direction has a tiny negative y), not 0.
  Vec3f d = square_to_uniform_hemisphere({0.3f, kLastU});
  EXPECT_LT(d.y, 0.f);
  EXPECT_EQ(uniform_hemisphere_to_square(d).y, kLastU);
  EXPECT_EQ(square_to_uniform_sphere({0.3f, 0.f}).y, 0.f);
  EXPECT_EQ(uniform_sphere_to_square(square_to_uniform_sphere({0.3f, 0.f})).y, 0.f);
}

TEST(Warp, ConcentricDisk) {
  EXPECT_EQ(square_to_uniform_disk_concentric({0.5f, 0.5f}), Vec2f(0, 0));
  EXPECT_EQ(uniform_disk_to_square_concentric({0, 0}), Vec2f(0.5f, 0.5f));
  // The square's boundary maps onto the circle.
  for (float t : grid()) {
    EXPECT_NEAR(length(square_to_uniform_disk_concentric({0, t})), 1.f, 1e-6f);
    EXPECT_NEAR(length(square_to_uniform_disk_concentric({t, 0})), 1.f, 1e-6f);
  }
  // Round trip on the grid, points inside the disk.
  for (float ux : grid()) {
    for (float uy : grid()) {
      Vec2f u(ux, uy), p = square_to_uniform_disk_concentric(u);
      ASSERT_GT(square_to_uniform_disk_concentric_pdf(p), 0.f) << u;
      Vec2f back = uniform_disk_to_square_concentric(p);
      EXPECT_NEAR(back.x, u.x, kRoundTrip) << u;
      EXPECT_NEAR(back.y, u.y, kRoundTrip) << u;
    }
  }
  // Random disk points come back.
  Pcg32 rng(2, 2);
  for (int k = 0; k < 20000; ++k) {
    Vec2f p(2 * rng.next_float() - 1, 2 * rng.next_float() - 1);
    if (dot(p, p) > 1) continue;
    Vec2f again = square_to_uniform_disk_concentric(uniform_disk_to_square_concentric(p));
    EXPECT_NEAR(again.x, p.x, kRoundTrip) << p;
    EXPECT_NEAR(again.y, p.y, kRoundTrip) << p;
  }
  // The density integrates to 1 in polar coordinates (midpoint rule, exact for the linear
  // integrand 2 pi r pdf) and is 0 outside.
  double integral = 0;
  const int nr = 512, np = 64;
  for (int i = 0; i < nr; ++i) {
    double r = (i + 0.5) / nr;
    for (int j = 0; j < np; ++j) {
      double phi = (j + 0.5) * 2 * kPiD / np;
      Vec2f p(static_cast<float>(r * std::cos(phi)), static_cast<float>(r * std::sin(phi)));
      integral += square_to_uniform_disk_concentric_pdf(p) * r * (1.0 / nr) * (2 * kPiD / np);
    }
  }
  EXPECT_NEAR(integral, 1.0, kFloatSlack);
  EXPECT_EQ(square_to_uniform_disk_concentric_pdf({0.8f, 0.61f}), 0.f);
}

TEST(Warp, Triangle) {
  for (float ux : grid()) {
    for (float uy : grid()) {
      Vec2f u(ux, uy), b = square_to_uniform_triangle(u);
      ASSERT_EQ(square_to_uniform_triangle_pdf(b), 2.f) << u << " -> " << b;
      Vec2f back = uniform_triangle_to_square(b);
      EXPECT_NEAR(back.x, u.x, kRoundTrip) << u;
      EXPECT_NEAR(back.y, u.y, kRoundTrip) << u;
    }
  }
  // The corners: u = 0 is vertex 2 (b = 0), the square's far corner is near b0 + b1 = 1.
  EXPECT_EQ(square_to_uniform_triangle({0, 0}), Vec2f(0, 0));
  Vec2f far = square_to_uniform_triangle({kLastU, kLastU});
  EXPECT_NEAR(far.x + far.y, 1.f, 1e-6f);
  // Random barycentrics come back.
  Pcg32 rng(4, 4);
  for (int k = 0; k < 20000; ++k) {
    Vec2f b(rng.next_float(), rng.next_float());
    if (b.x + b.y > 1) b = Vec2f(1 - b.x, 1 - b.y);
    Vec2f again = square_to_uniform_triangle(uniform_triangle_to_square(b));
    EXPECT_NEAR(again.x, b.x, kRoundTrip) << b;
    EXPECT_NEAR(again.y, b.y, kRoundTrip) << b;
  }
  // Density: integrate over b0 in [0, 1], b1 = s (1 - b0) with s in [0, 1] (Jacobian
  // 1 - b0, linear, so the midpoint rule is exact); 0 outside.
  double integral = 0;
  const int n = 512;
  for (int i = 0; i < n; ++i) {
    double b0 = (i + 0.5) / n;
    for (int j = 0; j < n; ++j) {
      double b1 = (j + 0.5) / n * (1 - b0);
      integral +=
          square_to_uniform_triangle_pdf(Vec2f(static_cast<float>(b0), static_cast<float>(b1))) *
          (1 - b0) / (double(n) * n);
    }
  }
  EXPECT_NEAR(integral, 1.0, kFloatSlack);
  EXPECT_EQ(square_to_uniform_triangle_pdf({0.6f, 0.5f}), 0.f);
  EXPECT_EQ(square_to_uniform_triangle_pdf({-0.01f, 0.5f}), 0.f);
}

}  // namespace
}  // namespace nrlab
