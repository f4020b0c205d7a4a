// Shared helpers of the BSDF tests: representative materials of every MaterialType, directions
// by cosine, a magnifying map of the sphere for sharp lobes, and deterministic quadrature of
// functions of direction.
#pragma once

#include <cmath>
#include <functional>
#include <queue>
#include <string>
#include <vector>

#include "core/bsdf/bsdf.h"
#include "core/scene/scene.h"

namespace nrlab::testing {

/// Every MaterialType value: the name table scene files are parsed with (a new type must be
/// added there to be parsed or printed), so a new type is picked up without editing this list.
inline std::vector<MaterialType> all_material_types() {
  std::vector<MaterialType> types;
  for (const auto& e : kMaterialTypes.entries) types.push_back(e.value);
  return types;
}

/// A named material for parameterized tests.
struct MaterialCase {
  std::string name;  ///< letters, digits and '_' only (test names)
  Material material;
};

inline Material make_material(MaterialType type) {
  Material m;
  m.type = type;
  return m;
}

/// Representative materials of `type`: several parameter sets spanning the parameter space
/// (roughness 0.05 / 0.3 / 0.8, exponents 1 / 20 / 300, solid and thin, both Fresnel models).
/// The switch has no default, so -Wswitch flags a MaterialType added without cases here.
inline std::vector<MaterialCase> representative_materials(MaterialType type) {
  std::vector<MaterialCase> cases;
  auto add = [&](const std::string& name, auto&& set) {
    Material m = make_material(type);
    set(m);
    cases.push_back({to_string(type) + "_" + name, m});
  };
  switch (type) {
    case MaterialType::Diffuse:
      add("grey", [](Material& m) { m.base_color = Rgb(0.8f); });
      add("coloured", [](Material& m) { m.base_color = Rgb(0.9f, 0.5f, 0.1f); });
      break;
    case MaterialType::Phong:
    case MaterialType::BlinnPhong:
      add("n1", [](Material& m) {
        m.base_color = Rgb(0.5f);
        m.specular = Rgb(0.5f);
        m.exponent = 1;
      });
      add("n20", [](Material& m) {
        m.base_color = Rgb(0.2f, 0.3f, 0.1f);
        m.specular = Rgb(0.7f);
        m.exponent = 20;
      });
      add("n300_specular_only", [](Material& m) {
        m.base_color = Rgb(0.f);
        m.specular = Rgb(1.f);
        m.exponent = 300;
      });
      break;
    case MaterialType::Conductor:
      add("r005_gold", [](Material& m) {
        m.roughness = 0.05f;
        m.eta = {0.143f, 0.374f, 1.442f};
        m.k = {3.983f, 2.385f, 1.603f};
      });
      add("r03_schlick", [](Material& m) {
        m.roughness = 0.3f;
        m.use_schlick = true;
        m.base_color = Rgb(0.9f, 0.6f, 0.3f);
      });
      add("r08_copper", [](Material& m) { m.roughness = 0.8f; });
      break;
    case MaterialType::Dielectric:
      add("r005", [](Material& m) { m.roughness = 0.05f; });
      add("r03", [](Material& m) { m.roughness = 0.3f; });
      add("r08_tinted", [](Material& m) {
        m.roughness = 0.8f;
        m.base_color = Rgb(0.9f, 0.7f, 0.5f);
      });
      add("r03_thin", [](Material& m) {
        m.roughness = 0.3f;
        m.thin_walled = true;
      });
      add("r03_bubble", [](Material& m) {  // air in water: eta < 1
        m.roughness = 0.3f;
        m.ior = 1.f / 1.33f;
      });
      break;
    case MaterialType::Mirror:
      add("tinted", [](Material& m) { m.base_color = Rgb(0.9f, 0.8f, 0.7f); });
      break;
    case MaterialType::Pbr:
      add("plastic_r03", [](Material& m) {
        m.base_color = Rgb(0.7f, 0.2f, 0.2f);
        m.roughness = 0.3f;
      });
      add("metal_r005", [](Material& m) {
        m.base_color = Rgb(0.95f, 0.8f, 0.4f);
        m.metallic = 1;
        m.roughness = 0.05f;
      });
      add("half_metal_r08", [](Material& m) {
        m.base_color = Rgb(0.5f, 0.6f, 0.7f);
        m.metallic = 0.5f;
        m.roughness = 0.8f;
      });
      add("smooth_plastic", [](Material& m) {
        m.base_color = Rgb(0.3f, 0.6f, 0.3f);
        m.roughness = 0;
      });
      add("glass_r03", [](Material& m) {
        m.base_color = Rgb(0.9f, 1.f, 0.9f);
        m.roughness = 0.3f;
        m.transmission = 1;
      });
      add("thin_mix_r03", [](Material& m) {
        m.base_color = Rgb(0.8f, 0.6f, 0.9f);
        m.metallic = 0.2f;
        m.roughness = 0.3f;
        m.transmission = 0.6f;
        m.thin_walled = true;
      });
      add("glass_r005", [](Material& m) {
        m.roughness = 0.05f;
        m.transmission = 1;
        m.base_color = Rgb(1.f);
      });
      break;
  }
  return cases;
}

/// Every representative material of every type.
inline std::vector<MaterialCase> all_representative_materials() {
  std::vector<MaterialCase> all;
  for (MaterialType t : all_material_types())
    for (MaterialCase& c : representative_materials(t)) all.push_back(std::move(c));
  return all;
}

/// The BxDF of a material without textures.
inline Bxdf bxdf_of(const Material& m) {
  static const Scene kEmpty;
  return make_bxdf(kEmpty, m, Vec2f(0.5f));
}

/// Perceptual roughness of the material's microfacet lobes, or -1 when it has none.
inline float microfacet_roughness(const Material& m) {
  switch (m.type) {
    case MaterialType::Conductor:
    case MaterialType::Dielectric:
    case MaterialType::Pbr:
      return m.roughness;
    default:
      return -1;
  }
}

/// The unit local direction with cos(theta) = c (negative: below the surface) and azimuth phi.
inline Vec3f direction(float c, float phi = 0.4f) {
  const float s = std::sqrt(std::max(0.f, 1 - c * c));
  return {s * std::cos(phi), s * std::sin(phi), c};
}

inline Vec3d to_double(const Vec3f& v) {
  return Vec3d(v);
}

/// A bijection of the sphere that magnifies the neighbourhood of `center`: the direction at
/// angle theta from the center (azimuth phi around it) maps to the zoomed direction at angle
/// theta' = pi log(1 + theta / s) / log(1 + pi / s) from +z (same phi). A lobe of width ~s
/// then spreads over the whole theta' range, so uniform (theta', phi) bins and midpoint
/// quadrature resolve it. s <= 0 is the identity.
class ZoomMap {
 public:
  ZoomMap() = default;
  ZoomMap(const Vec3f& center, double scale) : m_scale(scale) {
    const Vec3d c = normalize(to_double(center));
    // Duff et al.'s basis in double precision.
    const double sign = std::copysign(1.0, c.z), a = -1 / (sign + c.z), b = c.x * c.y * a;
    m_s = {1 + sign * c.x * c.x * a, sign * b, -sign * c.x};
    m_t = {b, sign + c.y * c.y * a, -c.y};
    m_c = c;
    if (m_scale > 0) m_log = std::log1p(kPiD / m_scale);
  }

  bool identity() const { return !(m_scale > 0); }

  /// The zoomed direction of w (in the zoom's own frame: the center is +z).
  Vec3f to_zoomed(const Vec3f& w) const {
    if (identity()) return w;
    const Vec3d wd = to_double(w);
    const double x = dot(wd, m_s), y = dot(wd, m_t), z = dot(wd, m_c);
    const double theta = std::atan2(std::sqrt(x * x + y * y), z), phi = std::atan2(y, x);
    const double tz = kPiD * std::log1p(theta / m_scale) / m_log;
    return Vec3f(Vec3d(std::sin(tz) * std::cos(phi), std::sin(tz) * std::sin(phi), std::cos(tz)));
  }

  /// The direction whose zoomed image is wz, and the Jacobian d omega / d omega' there (a
  /// density per unit solid angle of w becomes one of wz when multiplied by it).
  std::pair<Vec3f, double> from_zoomed(const Vec3f& wz) const {
    if (identity()) return {wz, 1.0};
    const Vec3d z = to_double(wz);
    const double tz = std::atan2(std::sqrt(z.x * z.x + z.y * z.y), z.z), phi = std::atan2(z.y, z.x);
    const double theta = m_scale * std::expm1(tz * m_log / kPiD);
    const double dtheta = (theta + m_scale) * m_log / kPiD;  // d theta / d theta'
    const double st = std::sin(theta), stz = std::sin(tz);
    const double jac = stz > 0 ? st / stz * dtheta : dtheta * dtheta;
    const Vec3d w = m_s * (st * std::cos(phi)) + m_t * (st * std::sin(phi)) + m_c * std::cos(theta);
    return {Vec3f(w), jac};
  }

 private:
  static constexpr double kPiD = 3.14159265358979323846;
  double m_scale = 0, m_log = 1;
  Vec3d m_s{1, 0, 0}, m_t{0, 1, 0}, m_c{0, 0, 1};
};

/// Midpoint quadrature of g over the sphere with n_theta x 2 n_theta cells in the zoomed
/// (theta', phi) coordinates of `zoom` (the identity: plain spherical coordinates).
inline double integrate_sphere(const std::function<double(const Vec3f&)>& g, const ZoomMap& zoom,
                               int n_theta) {
  constexpr double kPiD = 3.14159265358979323846;
  const int n_phi = 2 * n_theta;
  const double dt = kPiD / n_theta, dp = 2 * kPiD / n_phi;
  double sum = 0;
  for (int i = 0; i < n_theta; ++i) {
    const double t = (i + 0.5) * dt, st = std::sin(t), ct = std::cos(t);
    for (int j = 0; j < n_phi; ++j) {
      const double p = (j + 0.5) * dp;
      const Vec3f wz(Vec3d(st * std::cos(p), st * std::sin(p), ct));
      const auto [w, jac] = zoom.from_zoomed(wz);
      sum += g(w) * jac * st;
    }
  }
  return sum * dt * dp;
}

/// An integral and an estimate of its error.
struct Quadrature {
  double value = 0;
  double error = 0;
};

/// Adaptive Gauss-Legendre quadrature of g over the sphere in spherical coordinates (theta
/// from +z). Starts from 16 x 32 cells; each cell is integrated with 4 x 4 and 8 x 8 point
/// product rules, and the cell whose rules differ most is split 2 x 2 until the differences
/// sum to at most `tolerance` or `max_evaluations` is spent. `error` is that sum: for smooth
/// integrands a large overestimate (the 8-point rule is far more accurate than the 4-point
/// one), near kinks and sharp peaks an estimate of the right order. The horizon
/// theta = pi / 2 is a cell edge at every depth, so a lobe cut off there costs nothing.
inline Quadrature integrate_sphere_adaptive(const std::function<double(const Vec3f&)>& g,
                                            double tolerance = 1e-6,
                                            int64_t max_evaluations = 4'000'000) {
  constexpr double kPiD = 3.14159265358979323846;
  // Gauss-Legendre nodes and weights on [-1, 1] (4 and 8 points; symmetric halves).
  static constexpr double kX4[] = {0.3399810435848563, 0.8611363115940526};
  static constexpr double kW4[] = {0.6521451548625461, 0.3478548451374538};
  static constexpr double kX8[] = {0.1834346424956498, 0.5255324099163290, 0.7966664774136267,
                                   0.9602898564975363};
  static constexpr double kW8[] = {0.3626837833783620, 0.3137066458778873, 0.2223810344533745,
                                   0.1012285362903763};
  int64_t evaluations = 0;
  auto rule = [&](double t0, double ht, double p0, double hp, const double* x, const double* w,
                  int half) {
    double sum = 0;
    for (int a = 0; a < 2 * half; ++a) {
      const double xa = a < half ? -x[a] : x[a - half], wa = w[a < half ? a : a - half];
      const double t = t0 + ht * 0.5 * (1 + xa), st = std::sin(t), ct = std::cos(t);
      for (int b = 0; b < 2 * half; ++b) {
        const double xb = b < half ? -x[b] : x[b - half], wb = w[b < half ? b : b - half];
        const double p = p0 + hp * 0.5 * (1 + xb);
        sum += wa * wb * g(Vec3f(Vec3d(st * std::cos(p), st * std::sin(p), ct))) * st;
      }
    }
    evaluations += 4 * half * half;
    return sum * ht * hp / 4;
  };
  struct Cell {
    double error, t0, ht, p0, hp, value;
    bool operator<(const Cell& o) const { return error < o.error; }
  };
  auto make_cell = [&](double t0, double ht, double p0, double hp) {
    const double fine = rule(t0, ht, p0, hp, kX8, kW8, 4);
    const double coarse = rule(t0, ht, p0, hp, kX4, kW4, 2);
    return Cell{std::abs(fine - coarse), t0, ht, p0, hp, fine};
  };
  std::priority_queue<Cell> cells;
  double total_error = 0;
  const int nt = 16, np = 32;
  for (int i = 0; i < nt; ++i)
    for (int j = 0; j < np; ++j) {
      const Cell c = make_cell(i * kPiD / nt, kPiD / nt, j * 2 * kPiD / np, 2 * kPiD / np);
      total_error += c.error;
      cells.push(c);
    }
  // Refine the worst cell while the estimated total error is too large.
  while (total_error > tolerance && evaluations < max_evaluations) {
    const Cell c = cells.top();
    cells.pop();
    total_error -= c.error;
    const double th = c.ht / 2, ph = c.hp / 2;
    for (const Cell& k :
         {make_cell(c.t0, th, c.p0, ph), make_cell(c.t0 + th, th, c.p0, ph),
          make_cell(c.t0, th, c.p0 + ph, ph), make_cell(c.t0 + th, th, c.p0 + ph, ph)}) {
      total_error += k.error;
      cells.push(k);
    }
  }
  Quadrature q;
  while (!cells.empty()) {
    q.value += cells.top().value;
    q.error += cells.top().error;
    cells.pop();
  }
  return q;
}

/// The directional albedo's delta part: sum over the delta lobes of their weights
/// f |cos| / pdf x pdf, from a scan of uc over `n` midpoints (u fixed: delta lobes ignore it).
/// A lobe chosen with probability p is hit by p n +- 1 of the points, so the error is at most
/// max(weight / p) / n per channel.
inline Rgb delta_albedo(const Bxdf& bxdf, const Vec3f& wo, TransportMode mode, int n = 8192) {
  Rgb sum(0.f);
  for (int k = 0; k < n; ++k) {
    const float uc = (static_cast<float>(k) + 0.5f) / static_cast<float>(n);
    const auto s = sample(bxdf, wo, uc, Vec2f(0.5f), mode);
    if (s && s->specular() && s->pdf > 0) sum += s->f * (std::abs(s->wi.z) / s->pdf);
  }
  return sum / static_cast<float>(n);
}

/// The directional albedo integral f(wo, wi) |cos(wi)| d wi of the non-delta lobes (one
/// channel), by adaptive quadrature.
inline Quadrature non_delta_albedo(const Bxdf& bxdf, const Vec3f& wo, TransportMode mode,
                                   int channel, double tolerance = 1e-5) {
  return integrate_sphere_adaptive(
      [&](const Vec3f& wi) {
        return static_cast<double>(eval(bxdf, wo, wi, mode)[channel]) * std::abs(wi.z);
      },
      tolerance);
}

}  // namespace nrlab::testing
