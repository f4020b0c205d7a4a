// Spherical harmonics basis and SH irradiance against analytic answers.
#include <cmath>

#include "classical/probes/sh_irradiance.h"
#include "tests/testing/testing.h"

namespace nrlab {
namespace {

TEST(SphericalHarmonics, BasisIsOrthonormal) {
  // Midpoint quadrature over (cos theta, phi); polynomials of degree <= 8 integrate to ~1e-4.
  const int n = 200;
  std::vector<double> gram(25 * 25, 0.0);
  float y[25];
  for (int i = 0; i < n; ++i) {
    double z = -1 + (i + 0.5) * 2.0 / n, r = std::sqrt(1 - z * z);
    for (int j = 0; j < 2 * n; ++j) {
      double phi = (j + 0.5) * kPi / n;
      sh_eval(4,
              Vec3f(static_cast<float>(r * std::cos(phi)), static_cast<float>(r * std::sin(phi)),
                    static_cast<float>(z)),
              y);
      for (int a = 0; a < 25; ++a)
        for (int b = 0; b < 25; ++b) gram[static_cast<size_t>(a * 25 + b)] += y[a] * y[b];
    }
  }
  double cell = (2.0 / n) * (kPi / n);
  for (int a = 0; a < 25; ++a)
    for (int b = 0; b < 25; ++b)
      EXPECT_NEAR(gram[static_cast<size_t>(a * 25 + b)] * cell, a == b ? 1.0 : 0.0, 1e-3)
          << a << "," << b;
}

TEST(ShIrradiance, ConstantAndCosineEnvironments) {
  using classical::ShRgb9;
  // Constant radiance L: irradiance is pi L for every normal.
  ShRgb9 e = classical::irradiance_from_radiance(
      classical::project_radiance([](const Vec3f&) { return Rgb(2.f); }));
  for (Vec3f n : {Vec3f(0, 0, 1), Vec3f(1, 0, 0), normalize(Vec3f(1, -2, 3))})
    EXPECT_NEAR(e.eval(n).x, 2 * kPi, 1e-3);
  // Radiance max(0, z) ("sky" from +z): E(n = +z) = integral of cos^2 over the hemisphere
  // = 2 pi / 3, E(-z) = 0. The degree-2 truncation is within 1% of these for this lobe's
  // smooth part (the known error of the 9-coefficient approximation, Ramamoorthi-Hanrahan).
  ShRgb9 sky = classical::irradiance_from_radiance(
      classical::project_radiance([](const Vec3f& d) { return Rgb(std::max(0.f, d.z)); }, 128));
  EXPECT_NEAR(sky.eval({0, 0, 1}).x, 2 * kPi / 3, 0.03 * 2 * kPi / 3);
  EXPECT_NEAR(sky.eval({0, 0, -1}).x, 0.0, 0.03 * 2 * kPi / 3);
}

}  // namespace
}  // namespace nrlab
