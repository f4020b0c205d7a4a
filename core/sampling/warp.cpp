#include "core/sampling/warp.h"

#include <cmath>
#include <cstdint>

#include "core/base/check.h"
#include "core/math/common.h"

namespace nrlab {

namespace {

/// u clamped to [0, kOneMinusEpsilon]: inverses evaluate trigonometric functions of points on
/// the domain's boundary, and round-off can land a hair outside [0, 1).
float to_unit(float u) {
  return clamp(u, 0.f, kOneMinusEpsilon);
}

/// (cos 2 pi u, sin 2 pi u) for u in [0, 1). For u >= 1/2 the angle is taken as -2 pi (1 - u),
/// where 1 - u is exact (Sterbenz), so points just below u = 1 get a negative sine as they
/// should; 2 pi u in float could round to or past 2 pi and wrap them onto u = 0.
Vec2f unit_circle(float u) {
  if (u < 0.5f) {
    float phi = 2 * kPi * u;
    return {std::cos(phi), std::sin(phi)};
  }
  float phi = 2 * kPi * (1 - u);
  return {std::cos(phi), -std::sin(phi)};
}

/// The inverse of unit_circle for the direction (x, y) (not necessarily normalized).
float circle_to_unit(float y, float x) {
  // At a pole the azimuth is undefined; signed zeros would make atan2 return +-pi there.
  if (x == 0 && y == 0) return 0;
  float phi = std::atan2(y, x);  // (-pi, pi]
  return to_unit(phi >= 0 ? phi * kInv2Pi : 1 + phi * kInv2Pi);
}

/// 1 - w.z for a unit vector, accurate near the pole z = 1 where 1 - z cancels:
/// 1 - z = (1 - z^2) / (1 + z) = (x^2 + y^2) / (1 + z).
float one_minus_z(const Vec3f& w) {
  return w.z > 0 ? (w.x * w.x + w.y * w.y) / (1 + w.z) : 1 - w.z;
}

}  // namespace

// --- Disk ------------------------------------------------------------------------------------

Vec2f uniform_disk_to_square_concentric(Vec2f p) {
  float r = std::sqrt(p.x * p.x + p.y * p.y);
  if (r == 0) return {0.5f, 0.5f};
  float ox, oy;
  if (std::abs(p.x) >= std::abs(p.y)) {
    // Wedge around the x axis: the signed radius is ox, the angle in [-pi/4, pi/4] gives oy.
    float s = std::copysign(1.f, p.x);
    float theta = std::atan2(s * p.y, s * p.x);
    ox = s * r;
    oy = ox * theta / kPiOver4;
  } else {
    // Wedge around the y axis: the angle in [pi/4, 3 pi/4] gives ox.
    float s = std::copysign(1.f, p.y);
    float theta = std::atan2(s * p.y, s * p.x);
    oy = s * r;
    ox = oy * (kPiOver2 - theta) / kPiOver4;
  }
  return {to_unit((ox + 1) * 0.5f), to_unit((oy + 1) * 0.5f)};
}

float square_to_uniform_disk_concentric_pdf(Vec2f p) {
  // A few ulps of slack: rim points r (cos t, sin t) can have |p|^2 = 1 + 1 ulp.
  return p.x * p.x + p.y * p.y <= 1 + 4 * 0x1p-24f ? kInvPi : 0.f;
}

// --- Hemisphere ------------------------------------------------------------------------------

Vec3f square_to_uniform_hemisphere(Vec2f u) {
  float z = u.x;
  float r = safe_sqrt((1 - z) * (1 + z));  // factored: 1 - z^2 loses precision near z = 1
  Vec2f c = unit_circle(u.y);
  return {r * c.x, r * c.y, z};
}

Vec2f uniform_hemisphere_to_square(const Vec3f& w) {
  return {to_unit(w.z), circle_to_unit(w.y, w.x)};
}

float square_to_uniform_hemisphere_pdf(const Vec3f& w) {
  return w.z >= 0 ? kInv2Pi : 0.f;
}

Vec2f cosine_hemisphere_to_square(const Vec3f& w) {
  return uniform_disk_to_square_concentric({w.x, w.y});
}

float square_to_cosine_hemisphere_pdf(const Vec3f& w) {
  return w.z >= 0 ? w.z * kInvPi : 0.f;
}

// --- Sphere ----------------------------------------------------------------------------------

Vec3f square_to_uniform_sphere(Vec2f u) {
  float z = 1 - 2 * u.x;
  // sin(theta) = sqrt(1 - z^2) = 2 sqrt(u (1 - u)), without cancellation at the poles.
  float r = 2 * safe_sqrt(u.x * (1 - u.x));
  Vec2f c = unit_circle(u.y);
  return {r * c.x, r * c.y, z};
}

Vec2f uniform_sphere_to_square(const Vec3f& w) {
  return {to_unit(0.5f * one_minus_z(w)), circle_to_unit(w.y, w.x)};
}

float square_to_uniform_sphere_pdf(const Vec3f&) {
  return kInv4Pi;
}

// --- Cone ------------------------------------------------------------------------------------

Vec3f square_to_uniform_cone(Vec2f u, float cos_theta_max) {
  // a = 1 - cos(theta) is linear in u.x; sin^2 = a (2 - a) stays accurate for narrow cones.
  float a = u.x * (1 - cos_theta_max);
  float sin_theta = safe_sqrt(a * (2 - a));
  Vec2f c = unit_circle(u.y);
  return {sin_theta * c.x, sin_theta * c.y, 1 - a};
}

Vec2f uniform_cone_to_square(const Vec3f& w, float cos_theta_max) {
  return {to_unit(one_minus_z(w) / (1 - cos_theta_max)), circle_to_unit(w.y, w.x)};
}

float square_to_uniform_cone_pdf(const Vec3f& w, float cos_theta_max) {
  // Compared as 1 - z <= 1 - cos_theta_max, the form in which the sampler computed z: so a
  // sampled direction on the rim is never rounded outside (1 - (1 - a) is exact enough).
  if (1 - w.z > 1 - cos_theta_max) return 0.f;
  return 1.f / (2 * kPi * (1 - cos_theta_max));
}

// --- Triangle --------------------------------------------------------------------------------

Vec2f uniform_triangle_to_square(Vec2f b) {
  // b1 > b0 exactly when the sample came from above the diagonal (u.y > u.x).
  if (b.y > b.x) return {to_unit(2 * b.x), to_unit(b.x + b.y)};
  return {to_unit(b.x + b.y), to_unit(2 * b.y)};
}

float square_to_uniform_triangle_pdf(Vec2f b) {
  return b.x >= 0 && b.y >= 0 && b.x + b.y <= 1 ? 2.f : 0.f;
}

// --- Spherical Fibonacci ---------------------------------------------------------------------

namespace {

/// 1 / golden ratio = golden ratio - 1.
constexpr double kInvGolden = 0.61803398874989484820;
constexpr double kTwoPi = 6.28318530717958647692;

/// frac(i / golden ratio) with the product's rounding error recovered by an FMA, so large i
/// keep their azimuth to double precision.
double golden_fraction(int64_t i) {
  auto x = static_cast<double>(i);
  double p = x * kInvGolden;
  double err = std::fma(x, kInvGolden, -p);
  double f = (p - std::floor(p)) + err;
  return f < 0 ? f + 1 : (f >= 1 ? f - 1 : f);
}

struct Dir3d {
  double x, y, z;
};

/// Point i of the n-point set in double precision; sin(theta) from (2i+1)(2n-2i-1) / n^2,
/// exact at the poles where sqrt(1 - z^2) would cancel.
Dir3d fibonacci_point_d(int64_t i, int64_t n) {
  double a = static_cast<double>(2 * i + 1), b = static_cast<double>(2 * n - 2 * i - 1);
  double dn = static_cast<double>(n);
  double z = 1 - a / dn;
  double sin_theta = std::sqrt(a * b) / dn;
  double phi = kTwoPi * golden_fraction(i);
  return {sin_theta * std::cos(phi), sin_theta * std::sin(phi), z};
}

double distance2(const Dir3d& a, const Dir3d& b) {
  return sqr(a.x - b.x) + sqr(a.y - b.y) + sqr(a.z - b.z);
}

}  // namespace

Vec3f spherical_fibonacci_point(int i, int n) {
  NR_CHECK(i, >=, 0);
  NR_CHECK(i, <, n);
  Dir3d p = fibonacci_point_d(i, n);
  return {static_cast<float>(p.x), static_cast<float>(p.y), static_cast<float>(p.z)};
}

int spherical_fibonacci_nearest(const Vec3f& dir, int n) {
  NR_CHECK(n, >=, 1);
  double len = std::sqrt(sqr(double(dir.x)) + sqr(double(dir.y)) + sqr(double(dir.z)));
  NR_CHECK_MSG(len > 0 && std::isfinite(len), "spherical_fibonacci_nearest: direction {}", dir);
  const Dir3d d{dir.x / len, dir.y / len, dir.z / len};
  const auto nn = static_cast<int64_t>(n);

  // Lattice basis: index steps F_k and F_{k+1} (consecutive Fibonacci numbers) move a point
  // by (dphi, dz) = (2 pi frac(F / golden ratio) centred on 0, -2 F / n). Keinert et al.'s
  // k makes the cell closest to square at this latitude; at the poles (sin = 0) the log
  // argument vanishes and the smallest basis is used.
  double area = nn * kPi * std::sqrt(5.0) * std::max(0.0, (1 - d.z) * (1 + d.z));
  double log_golden2 = std::log(1 + 1 / kInvGolden);  // log(golden ratio^2)
  int k = area > 1 ? std::max(2, static_cast<int>(std::floor(std::log(area) / log_golden2))) : 2;
  int64_t f0 = 0, f1 = 1;  // F_0 and F_1, advanced to F_k and F_{k+1}
  for (int j = 0; j < k; ++j) {
    int64_t next = f0 + f1;
    f0 = f1;
    f1 = next;
  }
  auto centred_dphi = [](int64_t f) {
    double g = golden_fraction(f);
    return kTwoPi * (g > 0.5 ? g - 1 : g);
  };
  const double b00 = centred_dphi(f0), b01 = centred_dphi(f1);
  const double b10 = -2.0 * static_cast<double>(f0) / static_cast<double>(nn);
  const double b11 = -2.0 * static_cast<double>(f1) / static_cast<double>(nn);
  const double det = b00 * b11 - b01 * b10;

  // Lattice coordinates of the query relative to point 0 at (phi, z) = (0, 1 - 1/n). Any
  // branch of phi works: (2 pi, 0) is itself a lattice vector (by Cassini's identity).
  double phi = std::atan2(d.y, d.x);
  double dz = d.z - (1 - 1.0 / static_cast<double>(nn));
  auto ca = static_cast<int64_t>(std::floor((b11 * phi - b01 * dz) / det));
  auto cb = static_cast<int64_t>(std::floor((-b10 * phi + b00 * dz) / det));

  // The nearest point is one of the four corners of that cell (corners outside [0, n) do not
  // exist). Computed in double, this agrees with brute force in the tests for every n tried,
  // poles included; Keinert et al.'s reported misses come from single precision.
  int64_t best = 0;
  double best_d2 = kInfinity;
  for (int corner = 0; corner < 4; ++corner) {
    int64_t i = f0 * (ca + (corner & 1)) + f1 * (cb + (corner >> 1));
    if (i < 0 || i >= nn) continue;
    double d2 = distance2(d, fibonacci_point_d(i, nn));
    if (d2 < best_d2) {
      best_d2 = d2;
      best = i;
    }
  }
  if (best_d2 == kInfinity) {
    // Every corner fell off an end of the spiral (conceivable only next to a pole): search
    // the few points around the query's latitude instead.
    auto t = static_cast<int64_t>(std::floor((1 - d.z) * 0.5 * static_cast<double>(nn)));
    for (int64_t i = std::max<int64_t>(0, t - 8); i < std::min(nn, t + 9); ++i) {
      double d2 = distance2(d, fibonacci_point_d(i, nn));
      if (d2 < best_d2) {
        best_d2 = d2;
        best = i;
      }
    }
  }
  return static_cast<int>(best);
}

}  // namespace nrlab
