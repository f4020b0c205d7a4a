// Scenes and reference geometry shared by the light tests: emitters built from primitives, a
// double-precision ray-triangle intersection (the pdf the chi-square tests integrate sums
// pdf_li() over every light triangle a direction crosses) and Lambert's closed-form irradiance
// of a uniformly emitting polygon.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <optional>
#include <string>
#include <vector>

#include "core/lights/light.h"
#include "core/math/transform.h"
#include "core/sampling/pcg32.h"
#include "core/scene/scene.h"

namespace nrlab::testing {

constexpr double kPiD = 3.14159265358979323846;

/// Adds `mesh` with an emissive material of radiance `L` and one instance of it; returns the
/// instance index.
inline uint32_t add_emitter(Scene& scene, Mesh mesh, const Rgb& L, bool double_sided,
                            const Transform& world_from_object = {}) {
  Material m;
  m.name = "emitter" + std::to_string(scene.materials.size());
  m.emission = L;
  m.double_sided = double_sided;
  scene.materials.push_back(m);
  mesh.material = static_cast<int>(scene.materials.size() - 1);
  scene.meshes.push_back(std::move(mesh));
  Instance inst;
  inst.mesh = static_cast<int>(scene.meshes.size() - 1);
  inst.world_from_object = world_from_object;
  scene.instances.push_back(inst);
  return static_cast<uint32_t>(scene.instances.size() - 1);
}

/// One triangle (a, b, c), counter-clockwise seen from its front.
inline Mesh triangle_mesh(const Vec3f& a, const Vec3f& b, const Vec3f& c) {
  Mesh m;
  m.name = "triangle";
  m.positions = {a, b, c};
  m.triangles = {{0, 1, 2}};
  return m;
}

/// The world-space corners of triangle t of instance i.
inline std::array<Vec3f, 3> world_triangle(const Scene& scene, uint32_t i, uint32_t t) {
  const Instance& inst = scene.instances[i];
  const Mesh& mesh = scene.meshes[static_cast<size_t>(inst.mesh)];
  const Vec3u& tri = mesh.triangles[t];
  return {inst.world_from_object.point(mesh.positions[tri.x]),
          inst.world_from_object.point(mesh.positions[tri.y]),
          inst.world_from_object.point(mesh.positions[tri.z])};
}

/// Where the ray o + t d (t > 0) crosses triangle (a, b, c), two-sided, in double precision
/// (Moller-Trumbore); nullopt when it misses.
inline std::optional<Vec3d> intersect_triangle(const Vec3d& o, const Vec3d& d, const Vec3d& a,
                                               const Vec3d& b, const Vec3d& c) {
  const Vec3d e1 = b - a, e2 = c - a, pv = cross(d, e2);
  const double det = dot(e1, pv);
  if (det == 0) return std::nullopt;
  const Vec3d tv = o - a;
  const double u = dot(tv, pv) / det;
  if (u < 0 || u > 1) return std::nullopt;
  const Vec3d qv = cross(tv, e1);
  const double v = dot(d, qv) / det;
  if (v < 0 || u + v > 1) return std::nullopt;
  const double t = dot(e2, qv) / det;
  if (!(t > 0)) return std::nullopt;
  return o + d * t;
}

/// The density of "choose a light by power, then sample_li()" in direction w from ctx: the
/// sum over every area light triangle the ray crosses (sampling ignores occlusion) of
/// choice_pmf * pdf_li.
inline double area_lights_pdf(const Scene& scene, const LightSet& lights,
                              const LightSampleContext& ctx, const Vec3f& w) {
  double pdf = 0;
  for (uint32_t i = 0; i < scene.instances.size(); ++i) {
    const Mesh& mesh = scene.meshes[static_cast<size_t>(scene.instances[i].mesh)];
    for (uint32_t t = 0; t < mesh.triangles.size(); ++t) {
      const int64_t light = lights.area_light_index(i, t);
      if (light < 0) continue;
      const auto p = world_triangle(scene, i, t);
      auto hit = intersect_triangle(Vec3d(ctx.p), Vec3d(w), Vec3d(p[0]), Vec3d(p[1]), Vec3d(p[2]));
      if (!hit) continue;
      const auto l = static_cast<size_t>(light);
      pdf += double(lights.choice_pmf(l)) * lights.pdf_li(l, ctx, w, Vec3f(*hit), Vec3f(0, 0, 1));
    }
  }
  return pdf;
}

/// Lambert's formula: the irradiance at p with unit normal n from a planar polygon of uniform
/// radiance L (corners in order), E = L/2 |sum_i theta_i (n . g_i)| with theta_i the angle
/// between the unit vectors to corners i and i+1 and g_i the unit normal of their plane. Exact
/// when the whole polygon is above p's horizon.
inline double lambert_polygon_irradiance(const std::vector<Vec3d>& corners, const Vec3d& p,
                                         const Vec3d& n, double L) {
  double sum = 0;
  for (size_t i = 0; i < corners.size(); ++i) {
    const Vec3d a = normalize(corners[i] - p), b = normalize(corners[(i + 1) % corners.size()] - p);
    const Vec3d g = cross(a, b);
    const double theta = std::atan2(length(g), dot(a, b));
    sum += theta * dot(n, normalize(g));
  }
  return 0.5 * L * std::abs(sum);
}

/// Scene's environment-map convention (Environment in core/scene/scene.h), written out here
/// independently of core/lights: u = 0.5 + atan2(d.x, -d.z) / (2 pi), v = acos(d.y) / pi for
/// an environment-space direction d (any length).
inline Vec2f env_uv(const Vec3f& d_in) {
  const Vec3d d = normalize(Vec3d(d_in));
  const double u = 0.5 + std::atan2(d.x, -d.z) / (2 * kPiD);
  const double v = std::acos(std::clamp(d.y, -1.0, 1.0)) / kPiD;
  return {static_cast<float>(u), static_cast<float>(v)};
}
/// The inverse of env_uv.
inline Vec3f env_direction(const Vec2f& uv) {
  const double theta = kPiD * uv.y, phi = 2 * kPiD * (uv.x - 0.5);
  return Vec3f(
      Vec3d(std::sin(theta) * std::sin(phi), std::cos(theta), -std::sin(theta) * std::cos(phi)));
}

/// A uniform pair of floats in [0, 1).
inline Vec2f next_2d(Pcg32& rng) {
  const float x = rng.next_float();
  return {x, rng.next_float()};
}

/// Mean and standard error of a Monte Carlo estimate.
struct Estimate {
  double mean = 0, sigma = 0;
};

/// Accumulates samples in double (Welford).
class Accumulator {
 public:
  void add(double x) {
    ++m_n;
    const double d = x - m_mean;
    m_mean += d / static_cast<double>(m_n);
    m_m2 += d * (x - m_mean);
  }
  Estimate estimate() const {
    const double n = static_cast<double>(m_n);
    return {m_mean, std::sqrt(m_m2 / (n - 1) / n)};
  }

 private:
  int64_t m_n = 0;
  double m_mean = 0, m_m2 = 0;
};

}  // namespace nrlab::testing
