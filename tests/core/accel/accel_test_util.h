// Meshes and random numbers for the core/accel tests (header-only: only tests/**/test_*.cpp
// files are compiled).
#pragma once

#include <cmath>
#include <cstdint>
#include <map>
#include <utility>
#include <vector>

#include "core/math/frame.h"
#include "core/scene/primitives.h"
#include "core/scene/scene.h"

namespace nrlab::testing {

/// A small deterministic generator (SplitMix64), identical on every platform.
class TestRng {
 public:
  explicit TestRng(uint64_t seed) : m_state(seed) {}
  uint64_t next() {
    uint64_t z = (m_state += 0x9e3779b97f4a7c15ull);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
    return z ^ (z >> 31);
  }
  /// Uniform in [0, 1).
  float uniform() { return static_cast<float>(next() >> 40) * 0x1p-24f; }
  float uniform(float lo, float hi) { return lo + (hi - lo) * uniform(); }
  /// Uniform on the unit sphere.
  Vec3f unit_vector() {
    float z = 1.f - 2.f * uniform(), phi = 2.f * kPi * uniform();
    float r = std::sqrt(std::max(0.f, 1.f - z * z));
    return {r * std::cos(phi), r * std::sin(phi), z};
  }
  /// Uniform in the ball of radius `radius`.
  Vec3f in_ball(float radius) { return unit_vector() * (radius * std::cbrt(uniform())); }
  /// Uniform in the box [lo, hi].
  Vec3f in_box(const Vec3f& lo, const Vec3f& hi) {
    return {uniform(lo.x, hi.x), uniform(lo.y, hi.y), uniform(lo.z, hi.z)};
  }
  /// Uniform direction in the hemisphere around unit `n`.
  Vec3f in_hemisphere(const Vec3f& n) {
    Vec3f d = unit_vector();
    return dot(d, n) < 0 ? -d : d;
  }

 private:
  uint64_t m_state;
};

/// The scene library's icosphere (core/scene/primitives.h): shared vertices (watertight),
/// counter-clockwise seen from outside, unit normals; material 0.
inline Mesh make_icosphere(int subdivisions, float radius = 1.f, const Vec3f& center = Vec3f(0.f)) {
  Mesh m = nrlab::make_icosphere(center, radius, subdivisions);
  m.material = 0;
  return m;
}

/// The box [lo, hi] with each face split into n x n quads (two triangles each), outward
/// counter-clockwise. Vertices on shared edges are repeated with identical coordinates.
inline Mesh make_grid_box(const Vec3f& lo, const Vec3f& hi, int n = 1) {
  Mesh m;
  m.name = "box";
  m.material = 0;
  for (int axis = 0; axis < 3; ++axis) {
    for (int side = 0; side < 2; ++side) {
      // (u, v, axis) right-handed for the + face; swapped for the - face, so cross(u, v)
      // points outward.
      int u = (axis + 1) % 3, w = (axis + 2) % 3;
      if (side == 0) std::swap(u, w);
      const uint32_t base = static_cast<uint32_t>(m.positions.size());
      for (int j = 0; j <= n; ++j) {
        for (int i = 0; i <= n; ++i) {
          Vec3f p;
          p[axis] = side ? hi[axis] : lo[axis];
          // Exact grid coordinates at the ends: lerp with endpoints hit exactly.
          p[u] = i == n ? hi[u] : lo[u] + (hi[u] - lo[u]) * (static_cast<float>(i) / n);
          p[w] = j == n ? hi[w] : lo[w] + (hi[w] - lo[w]) * (static_cast<float>(j) / n);
          m.positions.push_back(p);
          Vec3f nrm(0.f);
          nrm[axis] = side ? 1.f : -1.f;
          m.normals.push_back(nrm);
        }
      }
      auto id = [&](int i, int j) { return base + static_cast<uint32_t>(j * (n + 1) + i); };
      for (int j = 0; j < n; ++j) {
        for (int i = 0; i < n; ++i) {
          m.triangles.push_back({id(i, j), id(i + 1, j), id(i + 1, j + 1)});
          m.triangles.push_back({id(i, j), id(i + 1, j + 1), id(i, j + 1)});
        }
      }
    }
  }
  return m;
}

/// A torus around the z axis (major radius R, minor r), closed and outward, non-convex.
inline Mesh make_torus(float major, float minor, int n_major, int n_minor) {
  Mesh m;
  m.name = "torus";
  m.material = 0;
  for (int i = 0; i < n_major; ++i) {
    for (int j = 0; j < n_minor; ++j) {
      double a = 2 * 3.14159265358979323846 * i / n_major,
             b = 2 * 3.14159265358979323846 * j / n_minor;
      Vec3d c(std::cos(a), std::sin(a), 0);
      Vec3d nrm = c * std::cos(b) + Vec3d(0, 0, std::sin(b));
      m.positions.push_back(
          Vec3f(c * static_cast<double>(major) + nrm * static_cast<double>(minor)));
      m.normals.push_back(Vec3f(nrm));
    }
  }
  auto id = [&](int i, int j) {
    return static_cast<uint32_t>((i % n_major) * n_minor + (j % n_minor));
  };
  for (int i = 0; i < n_major; ++i) {
    for (int j = 0; j < n_minor; ++j) {
      m.triangles.push_back({id(i, j), id(i + 1, j), id(i + 1, j + 1)});
      m.triangles.push_back({id(i, j), id(i + 1, j + 1), id(i, j + 1)});
    }
  }
  return m;
}

/// A scene holding `meshes`, one diffuse material, and one instance per (mesh, transform).
inline Scene make_scene(std::vector<Mesh> meshes,
                        const std::vector<std::pair<int, Transform>>& instances) {
  Scene s;
  s.name = "test";
  s.source = "test";
  s.meshes = std::move(meshes);
  s.materials.push_back(Material{});
  for (auto& m : s.meshes) m.material = 0;
  for (size_t i = 0; i < instances.size(); ++i)
    s.instances.push_back(
        Instance{"instance" + std::to_string(i), instances[i].first, instances[i].second});
  return s;
}

/// One mesh placed once by `world_from_object`.
inline Scene make_scene(Mesh mesh, const Transform& world_from_object = Transform()) {
  return make_scene(std::vector<Mesh>{std::move(mesh)}, {{0, world_from_object}});
}

}  // namespace nrlab::testing
