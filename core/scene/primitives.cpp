#include "core/scene/primitives.h"

#include <cmath>
#include <map>

#include "core/base/error.h"
#include "core/base/format.h"
#include "core/math/frame.h"

namespace nrlab {

namespace {

void require(bool ok, const std::string& what) {
  if (!ok) throw InputError(SourceLocation{}, what);
}

Vec3f unit_or(const Vec3f& v, const char* what) {
  float l = length(v);
  require(l > 0 && std::isfinite(l), format("{} {} must be a non-zero finite vector", what, v));
  return v / l;
}

}  // namespace

Mesh make_uv_sphere(const Vec3f& center, float radius, int segments, int rings) {
  require(radius > 0 && std::isfinite(radius), format("sphere radius {} must be positive", radius));
  require(segments >= 3 && rings >= 2,
          format("sphere needs segments >= 3 and rings >= 2 (got {}, {})", segments, rings));
  Mesh m;
  m.name = "sphere";
  // Unit directions per (ring, segment); the last column copies the first so that the seam is
  // bitwise identical, and pole rows are exact.
  auto dir = [&](int r, int s) {
    if (r == 0) return Vec3f(0, 1, 0);
    if (r == rings) return Vec3f(0, -1, 0);
    double theta = 3.14159265358979323846 * r / rings;
    double phi = 2 * 3.14159265358979323846 * (s % segments) / segments;
    return Vec3f(static_cast<float>(std::sin(theta) * std::cos(phi)),
                 static_cast<float>(std::cos(theta)),
                 static_cast<float>(-std::sin(theta) * std::sin(phi)));
  };
  for (int r = 0; r <= rings; ++r) {
    for (int s = 0; s <= segments; ++s) {
      Vec3f d = dir(r, s);
      m.positions.push_back(center + d * radius);
      m.normals.push_back(d);
      m.uvs.push_back({static_cast<float>(s) / static_cast<float>(segments),
                       static_cast<float>(r) / static_cast<float>(rings)});
    }
  }
  auto idx = [&](int r, int s) { return static_cast<uint32_t>(r * (segments + 1) + s); };
  for (int r = 0; r < rings; ++r) {
    for (int s = 0; s < segments; ++s) {
      uint32_t a = idx(r, s), b = idx(r + 1, s), c = idx(r + 1, s + 1), d = idx(r, s + 1);
      // Pole rows degenerate into single triangles (no zero-area triangles).
      if (r != 0) m.triangles.push_back({a, b, d});
      if (r != rings - 1) m.triangles.push_back({b, c, d});
    }
  }
  return m;
}

Mesh make_icosphere(const Vec3f& center, float radius, int subdivisions) {
  require(radius > 0 && std::isfinite(radius), format("sphere radius {} must be positive", radius));
  require(subdivisions >= 0 && subdivisions <= 9,
          format("icosphere subdivisions {} must be in [0, 9]", subdivisions));
  const float t = (1.f + std::sqrt(5.f)) / 2.f;
  std::vector<Vec3f> dirs = {{-1, t, 0}, {1, t, 0}, {-1, -t, 0}, {1, -t, 0},
                             {0, -1, t}, {0, 1, t}, {0, -1, -t}, {0, 1, -t},
                             {t, 0, -1}, {t, 0, 1}, {-t, 0, -1}, {-t, 0, 1}};
  for (auto& d : dirs) d = normalize(d);
  std::vector<Vec3u> faces = {{0, 11, 5}, {0, 5, 1},  {0, 1, 7},   {0, 7, 10}, {0, 10, 11},
                              {1, 5, 9},  {5, 11, 4}, {11, 10, 2}, {10, 7, 6}, {7, 1, 8},
                              {3, 9, 4},  {3, 4, 2},  {3, 2, 6},   {3, 6, 8},  {3, 8, 9},
                              {4, 9, 5},  {2, 4, 11}, {6, 2, 10},  {8, 6, 7},  {9, 8, 1}};
  for (int level = 0; level < subdivisions; ++level) {
    // Shared midpoints keyed by the sorted edge, so neighbouring faces reuse the same vertex.
    std::map<std::pair<uint32_t, uint32_t>, uint32_t> midpoint;
    auto mid = [&](uint32_t a, uint32_t b) {
      auto key = std::minmax(a, b);
      auto it = midpoint.find(key);
      if (it != midpoint.end()) return it->second;
      dirs.push_back(normalize(dirs[a] + dirs[b]));
      uint32_t i = static_cast<uint32_t>(dirs.size() - 1);
      midpoint.emplace(key, i);
      return i;
    };
    std::vector<Vec3u> next;
    next.reserve(faces.size() * 4);
    for (const auto& f : faces) {
      uint32_t ab = mid(f.x, f.y), bc = mid(f.y, f.z), ca = mid(f.z, f.x);
      next.push_back({f.x, ab, ca});
      next.push_back({f.y, bc, ab});
      next.push_back({f.z, ca, bc});
      next.push_back({ab, bc, ca});
    }
    faces = std::move(next);
  }
  Mesh m;
  m.name = "icosphere";
  for (const auto& d : dirs) {
    m.positions.push_back(center + d * radius);
    m.normals.push_back(d);
    m.uvs.push_back({0.5f + std::atan2(-d.z, d.x) * kInv2Pi, safe_acos(d.y) * kInvPi});
  }
  m.triangles = std::move(faces);
  return m;
}

Mesh make_box(const Vec3f& center, const Vec3f& size) {
  require(size.x > 0 && size.y > 0 && size.z > 0 && is_finite(size),
          format("box size {} must be positive", size));
  Mesh m;
  m.name = "box";
  Vec3f h = size * 0.5f;
  // Each face: normal, and two in-plane axes (u, v) with cross(u, v) = normal.
  const Vec3f normals[6] = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
  const Vec3f us[6] = {{0, 0, -1}, {0, 0, 1}, {1, 0, 0}, {1, 0, 0}, {1, 0, 0}, {-1, 0, 0}};
  for (int f = 0; f < 6; ++f) {
    Vec3f n = normals[f], u = us[f], v = cross(n, u);
    uint32_t base = static_cast<uint32_t>(m.positions.size());
    const float corner[4][2] = {{-1, -1}, {1, -1}, {1, 1}, {-1, 1}};
    for (const auto& c : corner) {
      Vec3f local = n + u * c[0] + v * c[1];
      m.positions.push_back(center + local * h);
      m.normals.push_back(n);
      m.uvs.push_back({0.5f * (c[0] + 1), 0.5f * (1 - c[1])});
    }
    m.triangles.push_back({base, base + 1, base + 2});
    m.triangles.push_back({base, base + 2, base + 3});
  }
  return m;
}

Mesh make_quad(const Vec3f& center, const Vec3f& normal_in, const Vec2f& size,
               const Vec3f& tangent) {
  require(size.x > 0 && size.y > 0 && is_finite(size),
          format("quad size {} must be positive", size));
  Vec3f n = unit_or(normal_in, "quad normal");
  Vec3f u = tangent - n * dot(tangent, n);
  u = length(u) > 1e-6f ? normalize(u) : Frame::from_z(n).s;
  Vec3f v = cross(n, u);
  Mesh m;
  m.name = "quad";
  const float corner[4][2] = {{-1, -1}, {1, -1}, {1, 1}, {-1, 1}};
  for (const auto& c : corner) {
    m.positions.push_back(center + u * (0.5f * size.x * c[0]) + v * (0.5f * size.y * c[1]));
    m.normals.push_back(n);
    m.uvs.push_back({0.5f * (c[0] + 1), 0.5f * (1 - c[1])});
  }
  m.triangles = {{0, 1, 2}, {0, 2, 3}};
  return m;
}

Mesh make_disk(const Vec3f& center, const Vec3f& normal_in, float radius, int segments) {
  require(radius > 0 && std::isfinite(radius), format("disk radius {} must be positive", radius));
  require(segments >= 3, format("disk segments {} must be at least 3", segments));
  Vec3f n = unit_or(normal_in, "disk normal");
  Frame f = Frame::from_z(n);
  Mesh m;
  m.name = "disk";
  m.positions.push_back(center);
  m.normals.push_back(n);
  m.uvs.push_back({0.5f, 0.5f});
  for (int s = 0; s < segments; ++s) {
    double phi = 2 * 3.14159265358979323846 * s / segments;
    float c = static_cast<float>(std::cos(phi)), sn = static_cast<float>(std::sin(phi));
    m.positions.push_back(center + (f.s * c + f.t * sn) * radius);
    m.normals.push_back(n);
    m.uvs.push_back({0.5f + 0.5f * c, 0.5f - 0.5f * sn});
  }
  for (int s = 0; s < segments; ++s)
    m.triangles.push_back(
        {0, static_cast<uint32_t>(1 + s), static_cast<uint32_t>(1 + (s + 1) % segments)});
  return m;
}

Mesh make_cylinder(const Vec3f& center, const Vec3f& axis_in, float radius, float height,
                   int segments, bool caps) {
  require(radius > 0 && height > 0 && std::isfinite(radius) && std::isfinite(height),
          format("cylinder radius {} and height {} must be positive", radius, height));
  require(segments >= 3, format("cylinder segments {} must be at least 3", segments));
  Vec3f a = unit_or(axis_in, "cylinder axis");
  Frame f = Frame::from_z(a);
  Vec3f bottom = center - a * (0.5f * height), top = center + a * (0.5f * height);
  Mesh m;
  m.name = "cylinder";
  std::vector<Vec3f> ring(static_cast<size_t>(segments));
  for (int s = 0; s < segments; ++s) {
    double phi = 2 * 3.14159265358979323846 * s / segments;
    ring[static_cast<size_t>(s)] =
        f.s * static_cast<float>(std::cos(phi)) + f.t * static_cast<float>(std::sin(phi));
  }
  // Side: a column of vertices per segment plus a duplicate seam column for UVs.
  for (int s = 0; s <= segments; ++s) {
    Vec3f d = ring[static_cast<size_t>(s % segments)];
    float u = static_cast<float>(s) / static_cast<float>(segments);
    m.positions.push_back(bottom + d * radius);
    m.normals.push_back(d);
    m.uvs.push_back({u, 1});
    m.positions.push_back(top + d * radius);
    m.normals.push_back(d);
    m.uvs.push_back({u, 0});
  }
  for (int s = 0; s < segments; ++s) {
    uint32_t b0 = static_cast<uint32_t>(2 * s), t0 = b0 + 1, b1 = b0 + 2, t1 = b0 + 3;
    m.triangles.push_back({b0, b1, t1});
    m.triangles.push_back({b0, t1, t0});
  }
  if (caps) {
    // Caps share the exact rim positions of the side, so the closed cylinder is watertight.
    for (int side = 0; side < 2; ++side) {
      Vec3f n = side == 0 ? -a : a;
      uint32_t c = static_cast<uint32_t>(m.positions.size());
      m.positions.push_back(side == 0 ? bottom : top);
      m.normals.push_back(n);
      m.uvs.push_back({0.5f, 0.5f});
      for (int s = 0; s < segments; ++s) {
        m.positions.push_back(m.positions[static_cast<size_t>(2 * s + side)]);
        m.normals.push_back(n);
        Vec3f d = ring[static_cast<size_t>(s)];
        m.uvs.push_back({0.5f + 0.5f * dot(d, f.s), 0.5f + 0.5f * dot(d, f.t)});
      }
      for (int s = 0; s < segments; ++s) {
        uint32_t i0 = c + 1 + static_cast<uint32_t>(s),
                 i1 = c + 1 + static_cast<uint32_t>((s + 1) % segments);
        if (side == 0)
          m.triangles.push_back({c, i1, i0});
        else
          m.triangles.push_back({c, i0, i1});
      }
    }
  }
  return m;
}

Mesh make_polygon(const std::vector<Vec3f>& corners) {
  require(corners.size() >= 3,
          format("a polygon needs at least 3 corners, got {}", corners.size()));
  for (const auto& c : corners) require(is_finite(c), format("polygon corner {} is not finite", c));
  // Newell's method: robust normal of a (nearly) planar polygon.
  Vec3f n(0.f);
  for (size_t i = 0; i < corners.size(); ++i) {
    const Vec3f& a = corners[i];
    const Vec3f& b = corners[(i + 1) % corners.size()];
    n += Vec3f((a.y - b.y) * (a.z + b.z), (a.z - b.z) * (a.x + b.x), (a.x - b.x) * (a.y + b.y));
  }
  require(length(n) > 0, "polygon corners are collinear (zero area)");
  n = normalize(n);
  Frame f = Frame::from_z(n);
  Mesh m;
  m.name = "polygon";
  Vec2f lo(kInfinity), hi(-kInfinity);
  for (const auto& c : corners) {
    Vec2f p(dot(c, f.s), dot(c, f.t));
    lo = {std::min(lo.x, p.x), std::min(lo.y, p.y)};
    hi = {std::max(hi.x, p.x), std::max(hi.y, p.y)};
  }
  for (const auto& c : corners) {
    m.positions.push_back(c);
    m.normals.push_back(n);
    Vec2f p(dot(c, f.s), dot(c, f.t));
    m.uvs.push_back({(p.x - lo.x) / std::max(1e-30f, hi.x - lo.x),
                     1 - (p.y - lo.y) / std::max(1e-30f, hi.y - lo.y)});
  }
  for (uint32_t i = 1; i + 1 < corners.size(); ++i) m.triangles.push_back({0, i, i + 1});
  return m;
}

void flip_faces(Mesh& mesh) {
  for (auto& t : mesh.triangles) std::swap(t.y, t.z);
  for (auto& n : mesh.normals) n = -n;
}

void transform_mesh(Mesh& mesh, const Transform& t) {
  for (auto& p : mesh.positions) p = t.point(p);
  for (auto& n : mesh.normals) {
    Vec3f tn = t.normal(n);
    float l = length(tn);
    n = l > 0 ? tn / l : n;
  }
  // A mirroring transform flips the geometric winding; restore counter-clockwise fronts.
  if (t.swaps_handedness())
    for (auto& tri : mesh.triangles) std::swap(tri.y, tri.z);
}

}  // namespace nrlab
