// Fresnel terms against closed forms and identities; the GGX distribution's normalizations
// (integral D cos = 1, visible normals integrate to 1), symmetries and the Schlick average
// table against a fresh quadrature. Deterministic quadrature; tolerances from its error.
#include <cmath>

#include "core/base/format.h"
#include "core/bsdf/fresnel.h"
#include "core/bsdf/microfacet.h"
#include "core/bsdf/schlick_average.h"
#include "tests/core/bsdf/bsdf_test_util.h"
#include "tests/testing/testing.h"

namespace nrlab::testing {
namespace {

TEST(Fresnel, DielectricNormalIncidenceIsF0) {
  for (float eta : {1.1f, 1.33f, 1.5f, 2.4f, 1 / 1.5f}) {
    const float f0 = sqr((eta - 1) / (eta + 1));
    EXPECT_NEAR(fresnel_dielectric(1, eta), f0, 1e-6f) << eta;
    EXPECT_NEAR(fresnel_dielectric(-1, eta), f0, 1e-6f) << eta;  // from inside: same
    EXPECT_NEAR(dielectric_f0(eta), f0, 1e-7f);
  }
  EXPECT_NEAR(dielectric_f0(1.5f), 0.04f, 1e-7f);
}

TEST(Fresnel, DielectricLimits) {
  // Index-matched: nothing reflects; grazing: everything does.
  EXPECT_EQ(fresnel_dielectric(0.5f, 1.f), 0.f);
  EXPECT_EQ(fresnel_dielectric(0.f, 1.5f), 1.f);
  EXPECT_EQ(fresnel_dielectric(0.f, 1.f), 1.f);
  // Total internal reflection beyond the critical angle, from inside.
  const float critical = std::sqrt(1 - 1 / sqr(1.5f));
  EXPECT_EQ(fresnel_dielectric(-(critical - 1e-3f), 1.5f), 1.f);
  EXPECT_LT(fresnel_dielectric(-(critical + 1e-3f), 1.5f), 1.f);
  for (float c = -1; c <= 1; c += 1.f / 64) {
    const float f = fresnel_dielectric(c, 1.5f);
    EXPECT_TRUE(f >= 0 && f <= 1) << c;
  }
}

TEST(Fresnel, DielectricIsSymmetricInIncidentAndTransmittedAngle) {
  // Stokes: the reflectance of a ray and of its refracted ray reversed are equal.
  for (float c = 0.05f; c <= 1; c += 0.05f) {
    const float eta = 1.5f;
    const float cos_t = std::sqrt(1 - (1 - c * c) / (eta * eta));
    EXPECT_NEAR(fresnel_dielectric(c, eta), fresnel_dielectric(-cos_t, eta), 1e-5f) << c;
  }
}

TEST(Fresnel, ConductorWithoutAbsorptionIsDielectric) {
  for (float c : {1.f, 0.8f, 0.4f, 0.1f, 0.01f}) {
    const Rgb f = fresnel_conductor(c, Rgb(1.5f, 1.33f, 2.f), Rgb(0.f));
    EXPECT_NEAR(f.x, fresnel_dielectric(c, 1.5f), 1e-5f) << c;
    EXPECT_NEAR(f.y, fresnel_dielectric(c, 1.33f), 1e-5f) << c;
    EXPECT_NEAR(f.z, fresnel_dielectric(c, 2.f), 1e-5f) << c;
  }
}

TEST(Fresnel, ConductorNormalIncidenceAndGrazing) {
  // ((n - 1)^2 + k^2) / ((n + 1)^2 + k^2) at normal incidence, 1 at grazing.
  const Rgb eta(0.2f, 0.92f, 1.1f), k(3.9f, 2.45f, 2.14f);
  const Rgb f = fresnel_conductor(1, eta, k), g = fresnel_conductor(0, eta, k);
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(f[i], (sqr(eta[i] - 1) + sqr(k[i])) / (sqr(eta[i] + 1) + sqr(k[i])), 1e-5f);
    EXPECT_NEAR(g[i], 1.f, 1e-6f);
  }
  // Vacuum-like eta = 1 + 0i: 0, and no NaN at grazing.
  EXPECT_NEAR(fresnel_conductor(0.7f, Rgb(1.f), Rgb(0.f)).x, 0.f, 1e-6f);
  EXPECT_TRUE(is_valid_value(fresnel_conductor(0.f, Rgb(1.f), Rgb(0.f))));
}

TEST(Fresnel, SchlickEndpointsAndThinSlab) {
  expect_near(fresnel_schlick(1.f, Rgb(0.3f, 0.5f, 0.9f)), Rgb(0.3f, 0.5f, 0.9f), 1e-7f);
  expect_near(fresnel_schlick(0.f, Rgb(0.3f, 0.5f, 0.9f)), Rgb(1.f), 1e-7f);
  EXPECT_NEAR(fresnel_schlick(-0.5f, 0.04f), fresnel_schlick(0.5f, 0.04f), 1e-7f);
  // Slab: 2R / (1 + R) (the closed form of the series) and 1 at grazing.
  const float r = fresnel_dielectric(1, 1.5f);
  EXPECT_NEAR(thin_slab_reflectance(1, 1.5f), 2 * r / (1 + r), 1e-6f);
  EXPECT_EQ(thin_slab_reflectance(0, 1.5f), 1.f);
  EXPECT_EQ(thin_slab_reflectance(0.5f, 1.f), 0.f);
}

/// Quadrature tolerance of the normalization integrals: the adaptive rule's own estimate
/// plus float evaluation of the integrand (relative 1e-6).
void expect_integral(const Quadrature& q, double expected, const std::string& what) {
  EXPECT_NEAR(q.value, expected, q.error + 1e-6 + 1e-4 * expected) << what;
}

TEST(TrowbridgeReitz, ProjectedDistributionIntegratesToOne) {
  for (auto [ax, ay] :
       {std::pair{0.0025f, 0.0025f}, {0.09f, 0.09f}, {0.5f, 0.5f}, {1.f, 1.f}, {0.05f, 0.4f}}) {
    const TrowbridgeReitz d(ax, ay);
    const Quadrature q = integrate_sphere_adaptive(
        [&](const Vec3f& wm) { return static_cast<double>(d.d(wm)) * std::max(0.f, wm.z); }, 1e-7);
    expect_integral(q, 1.0, d.to_string());
  }
}

TEST(TrowbridgeReitz, VisibleNormalsIntegrateToOne) {
  for (float a : {0.05f, 0.3f, 1.f})
    for (float c : {1.f, 0.5f, 0.05f, -0.7f}) {
      const TrowbridgeReitz d(a, a * 0.7f);
      const Vec3f w = direction(c, 0.8f);
      const Quadrature q = integrate_sphere_adaptive(
          [&](const Vec3f& wm) { return static_cast<double>(d.pdf(w, wm)); }, 1e-7);
      expect_integral(q, 1.0, d.to_string() + format(" cos {}", c));
    }
}

TEST(TrowbridgeReitz, SymmetriesAndLimits) {
  const TrowbridgeReitz d(0.3f, 0.3f);
  for (float c : {1.f, 0.6f, 0.1f, 1e-4f}) {
    const Vec3f w = direction(c);
    EXPECT_FLOAT_EQ(d.lambda(w), d.lambda(-w));
    EXPECT_FLOAT_EQ(d.lambda(w), d.lambda(flip_z(w)));
    EXPECT_GT(d.g1(w), 0.f);
    EXPECT_LE(d.g1(w), 1.f);
    EXPECT_LE(d.g(w, direction(0.5f)), std::min(d.g1(w), d.g1(direction(0.5f))) + 1e-6f);
  }
  EXPECT_EQ(d.lambda(Vec3f(1, 0, 0)), kInfinity);
  EXPECT_EQ(d.g1(Vec3f(1, 0, 0)), 0.f);
  EXPECT_EQ(d.pdf(Vec3f(1, 0, 0), Vec3f(0, 0, 1)), 0.f);
  EXPECT_EQ(d.d(Vec3f(0, 0, -1)), 0.f);
  EXPECT_EQ(d.lambda(Vec3f(0, 0, 1)), 0.f);
  // Smoothness threshold and the perceptual mapping.
  EXPECT_TRUE(TrowbridgeReitz::from_roughness(0).effectively_smooth());
  EXPECT_TRUE(TrowbridgeReitz::from_roughness(0.03f).effectively_smooth());
  EXPECT_FALSE(TrowbridgeReitz::from_roughness(0.05f).effectively_smooth());
  EXPECT_FLOAT_EQ(TrowbridgeReitz::from_roughness(0.5f).alpha_x(), 0.25f);
  EXPECT_FLOAT_EQ(TrowbridgeReitz::from_roughness(7.f).alpha_x(), 1.f);
}

TEST(TrowbridgeReitz, SampledNormalsAreVisibleAndUnit) {
  const TrowbridgeReitz d(0.4f, 0.1f);
  for (float c : {1.f, 0.3f, 1e-3f, 0.f, -0.5f}) {
    const Vec3f w = direction(c);
    const Vec3f wu = c < 0 ? -w : w;
    for (int i = 0; i < 32; ++i)
      for (int j = 0; j < 32; ++j) {
        const Vec3f wm = d.sample_wm(w, Vec2f(i / 32.f, j / 32.f));
        EXPECT_NEAR(length(wm), 1.f, 1e-5f);
        EXPECT_GT(wm.z, 0.f);
        EXPECT_GE(dot(wu, wm), -1e-5f) << "cos " << c;
      }
  }
}

/// S(mu, r) by adaptive quadrature over microfacet normals (independent of the table's
/// integration over the sampler's disk).
Quadrature fresh_schlick_average(float mu, float r) {
  const TrowbridgeReitz d = TrowbridgeReitz::from_roughness(r);
  const Vec3f wo = direction(mu, 0.f);
  return integrate_sphere_adaptive(
      [&](const Vec3f& wm) {
        return std::pow(1 - clamp(static_cast<double>(dot(wo, wm)), 0.0, 1.0), 5) * d.pdf(wo, wm);
      },
      1e-6);
}

TEST(SchlickAverage, MatchesFreshQuadratureAndLimits) {
  // Smooth: (1 - mu)^5 (row 0 of the table, linear in x = sqrt(mu) between grid points 1/32
  // apart: error at most h^2 max |d^2/dx^2 (1 - x^2)^5| / 8 = 10 / (8 32^2) = 1.2e-3).
  for (float mu : {0.f, 0.01f, 0.25f, 0.5f, 0.3f, 1.f})
    EXPECT_NEAR(average_schlick_weight(mu, 0), std::pow(1 - mu, 5), 1.2e-3f) << mu;
  EXPECT_NEAR(hemispherical_average_schlick_weight(0), 1.0 / 21, 2e-4);
  // Grid points (sqrt(mu) and r multiples of 1/32): the table's quadrature error (~2e-4).
  for (float r : {0.25f, 0.5f, 1.f})
    for (float mu : {sqr(4.f / 32), 0.25f, 1.f}) {
      const Quadrature q = fresh_schlick_average(mu, r);
      EXPECT_NEAR(average_schlick_weight(mu, r), q.value, 5e-4 + q.error) << r << " " << mu;
    }
  // Off the grid: plus bilinear interpolation (up to ~4e-3 near grazing, small roughness).
  for (float r : {0.17f, 0.5f, 0.93f})
    for (float mu : {0.07f, 0.41f, 0.88f}) {
      const Quadrature q = fresh_schlick_average(mu, r);
      EXPECT_NEAR(average_schlick_weight(mu, r), q.value, 4.5e-3 + q.error) << r << " " << mu;
    }
}

}  // namespace
}  // namespace nrlab::testing
