#include "core/bsdf/schlick_average.h"

#include <array>

#include "core/bsdf/microfacet.h"
#include "core/math/common.h"
#include "core/sampling/warp.h"

namespace nrlab {

namespace {

constexpr int kMuSteps = 32;     ///< cells in sqrt(cos(wo))
constexpr int kRoughSteps = 32;  ///< cells in roughness, where S is smooth
constexpr int kRadial = 8;       ///< Gauss-Legendre nodes in the disk's radial angle
constexpr int kAzimuthal = 16;   ///< midpoints in azimuth (periodic: converges geometrically)

struct Table {
  std::array<std::array<float, kMuSteps + 1>, kRoughSteps + 1> s{};
  std::array<float, kRoughSteps + 1> hemispherical{};
};

/// Gauss-Legendre nodes and weights on [0, 1], by Newton's method on P_n.
std::pair<std::array<double, kRadial>, std::array<double, kRadial>> gauss_legendre() {
  std::array<double, kRadial> x{}, w{};
  const double pi = 3.14159265358979323846;
  for (int i = 0; i < kRadial; ++i) {
    double z = std::cos(pi * (i + 0.75) / (kRadial + 0.5)), dp = 1;
    for (int iter = 0; iter < 100; ++iter) {
      double p0 = 1, p1 = z;  // P_0, P_1, then the recurrence up to P_n
      for (int k = 2; k <= kRadial; ++k) {
        const double p2 = ((2 * k - 1) * z * p1 - (k - 1) * p0) / k;
        p0 = p1;
        p1 = p2;
      }
      dp = kRadial * (z * p1 - p0) / (z * z - 1);
      const double step = p1 / dp;
      z -= step;
      if (std::abs(step) < 1e-15) break;
    }
    x[i] = 0.5 * (1 - z);
    w[i] = 1 / ((1 - z * z) * dp * dp);  // 2 / ((1 - z^2) P'^2), halved for [0, 1]
  }
  return {x, w};
}

/// S at the grid point (mu, r): the visible-normal sampler maps uniform points of the unit
/// disk to normals with the visible-normal density, so S is the disk average of the Schlick
/// weight. In the disk, radius sin(psi) turns the sqrt(1 - rho^2) of the lift onto the
/// hemisphere (infinite slope at the rim, where midpoint rules converge slowly) into
/// cos(psi); the area element is sin(psi) cos(psi) d psi d phi / pi.
double integrate(double mu, double r) {
  if (r == 0) return std::pow(1 - mu, 5);
  static const auto [gx, gw] = gauss_legendre();
  const float a = static_cast<float>(r * r);
  const TrowbridgeReitz distrib(a, a);
  const Vec3f wo(static_cast<float>(std::sqrt(std::max(0.0, 1 - mu * mu))), 0.f,
                 static_cast<float>(mu));
  const double pi = 3.14159265358979323846;
  double sum = 0;
  for (int i = 0; i < kRadial; ++i) {
    const double psi = gx[i] * pi / 2, rho = std::sin(psi);
    const double weight = gw[i] * (pi / 2) * rho * std::cos(psi) * (2 * pi / kAzimuthal) / pi;
    for (int j = 0; j < kAzimuthal; ++j) {
      const double phi = (j + 0.5) * 2 * pi / kAzimuthal;
      const Vec2f disk(static_cast<float>(rho * std::cos(phi)),
                       static_cast<float>(rho * std::sin(phi)));
      const Vec3f wm = distrib.sample_wm(wo, uniform_disk_to_square_concentric(disk));
      sum += weight * std::pow(1 - clamp(static_cast<double>(dot(wo, wm)), 0.0, 1.0), 5);
    }
  }
  return sum;
}

Table build() {
  Table t;
  for (int j = 0; j <= kRoughSteps; ++j) {
    const double r = static_cast<double>(j) / kRoughSteps;
    for (int i = 0; i <= kMuSteps; ++i)
      t.s[j][i] = static_cast<float>(integrate(sqr(static_cast<double>(i) / kMuSteps), r));
    // 2 integral S mu dmu = integral 4 x^3 S dx (mu = x^2) of the interpolant, which is linear
    // in x on each segment [a, b].
    double avg = 0;
    for (int i = 0; i < kMuSteps; ++i) {
      const double a = static_cast<double>(i) / kMuSteps, b = static_cast<double>(i + 1) / kMuSteps;
      const double sa = t.s[j][i], sb = t.s[j][i + 1], slope = (sb - sa) / (b - a);
      const double a4 = sqr(sqr(a)), b4 = sqr(sqr(b));
      const double int_x3 = b4 - a4;                                           // 4 x^3
      const double int_x3_offset = 4 * (b4 * b - a4 * a) / 5 - a * (b4 - a4);  // 4 x^3 (x - a)
      avg += sa * int_x3 + slope * int_x3_offset;
    }
    t.hemispherical[j] = static_cast<float>(avg);
  }
  return t;
}

const Table& table() {
  static const Table t = build();  // thread-safe one-time initialization
  return t;
}

/// Cell index and fraction of x in [0, 1] on a grid of `steps` cells.
std::pair<int, float> locate(float x, int steps) {
  // NaN and out-of-range inputs land on the nearest end of the table.
  const float g = std::isfinite(x) ? clamp(x, 0.f, 1.f) * steps : 0.f;
  const int i = std::min(static_cast<int>(g), steps - 1);
  return {i, g - static_cast<float>(i)};
}

}  // namespace

float average_schlick_weight(float cos_theta, float roughness) {
  const Table& t = table();
  // The table is uniform in sqrt(mu): S has a bump of width ~alpha at grazing cos_o, which a
  // uniform grid in mu (1/32 apart) would cut off.
  const auto [i, fi] = locate(std::sqrt(std::min(std::abs(cos_theta), 1.f)), kMuSteps);
  const auto [j, fj] = locate(roughness, kRoughSteps);
  const float s0 = lerp(fi, t.s[j][i], t.s[j][i + 1]);
  const float s1 = lerp(fi, t.s[j + 1][i], t.s[j + 1][i + 1]);
  return lerp(fj, s0, s1);
}

float hemispherical_average_schlick_weight(float roughness) {
  const Table& t = table();
  const auto [j, fj] = locate(roughness, kRoughSteps);
  return lerp(fj, t.hemispherical[j], t.hemispherical[j + 1]);
}

}  // namespace nrlab
