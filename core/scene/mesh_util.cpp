#include "core/scene/mesh_util.h"

#include <algorithm>
#include <cmath>

#include "core/base/error.h"
#include "core/base/format.h"
#include "core/base/log.h"

namespace nrlab {

namespace {

/// Unnormalized normal of triangle t (twice its area in length).
Vec3f face_normal(const Mesh& mesh, const Vec3u& t) {
  const Vec3f& p0 = mesh.positions[t.x];
  return cross(mesh.positions[t.y] - p0, mesh.positions[t.z] - p0);
}

bool is_degenerate(const Mesh& mesh, const Vec3u& t) {
  if (t.x == t.y || t.y == t.z || t.x == t.z) return true;
  Vec3f n = face_normal(mesh, t);
  return !is_finite(n) || (n.x == 0 && n.y == 0 && n.z == 0);
}

}  // namespace

size_t remove_degenerate_triangles(Mesh& mesh, const std::string& source) {
  auto end = std::remove_if(mesh.triangles.begin(), mesh.triangles.end(),
                            [&](const Vec3u& t) { return is_degenerate(mesh, t); });
  size_t n_removed = static_cast<size_t>(mesh.triangles.end() - end);
  mesh.triangles.erase(end, mesh.triangles.end());
  if (n_removed > 0)
    log_warn(
        "{}: mesh '{}': removed {} degenerate triangle{} (repeated vertex or zero area), {} left",
        source, mesh.name, n_removed, n_removed == 1 ? "" : "s", mesh.triangles.size());
  return n_removed;
}

std::vector<Vec3f> compute_vertex_normals(const Mesh& mesh) {
  const size_t nv = mesh.positions.size();
  std::vector<Vec3f> sum(nv, Vec3f(0.f));
  // Fallback for vertices whose weighted sum cancels: the first usable face normal seen.
  std::vector<Vec3f> first(nv, Vec3f(0.f));
  for (const Vec3u& t : mesh.triangles) {
    Vec3f n = face_normal(mesh, t);
    if (!is_finite(n) || length_squared(n) == 0) continue;
    for (uint32_t v : {t.x, t.y, t.z}) {
      sum[v] += n;
      if (length_squared(first[v]) == 0) first[v] = n;
    }
  }
  std::vector<Vec3f> normals(nv);
  for (size_t i = 0; i < nv; ++i) {
    float len = length(sum[i]);
    if (len > 0 && std::isfinite(len))
      normals[i] = sum[i] / len;
    else if (length_squared(first[i]) > 0)
      normals[i] = normalize(first[i]);
    else
      normals[i] = Vec3f(0, 0, 1);
  }
  return normals;
}

bool vertex_normals_are_flat(const Mesh& mesh) {
  if (mesh.normals.empty()) return false;
  // 1 - cos(tolerance), the largest departure of |cos| from 1 that counts as parallel.
  const double max_departure = 1 - std::cos(kFlatNormalTolerance);
  for (const Vec3u& t : mesh.triangles) {
    const Vec3d p0(mesh.positions[t.x]), p1(mesh.positions[t.y]), p2(mesh.positions[t.z]);
    const Vec3d c = cross(p1 - p0, p2 - p0);
    const double len = length(c);
    if (!(len > 0) || !std::isfinite(len)) continue;  // never hit: its normals never shade
    const Vec3d ng = c / len;
    for (const uint32_t v : {t.x, t.y, t.z}) {
      const Vec3d n(mesh.normals[v]);
      const double n_len = length(n);
      if (n_len == 0) continue;  // a zero normal shades with the face normal already
      if (!(1 - std::abs(dot(n, ng)) / n_len <= max_departure)) return false;
    }
  }
  return true;
}

void reverse_winding(Mesh& mesh) {
  for (Vec3u& t : mesh.triangles) std::swap(t.y, t.z);
}

void validate_mesh(const Mesh& mesh, const std::string& source) {
  auto fail = [&](const std::string& msg) {
    throw InputError(source, format("mesh '{}': {}", mesh.name, msg));
  };
  const size_t nv = mesh.positions.size();
  // Attribute arrays are either absent or one entry per vertex.
  if (!mesh.normals.empty() && mesh.normals.size() != nv)
    fail(format("{} normals for {} vertices", mesh.normals.size(), nv));
  if (!mesh.uvs.empty() && mesh.uvs.size() != nv)
    fail(format("{} UVs for {} vertices", mesh.uvs.size(), nv));
  if (!mesh.uvs1.empty() && mesh.uvs1.size() != nv)
    fail(format("{} second-set UVs for {} vertices", mesh.uvs1.size(), nv));
  // Every value finite.
  for (size_t i = 0; i < nv; ++i)
    if (!is_finite(mesh.positions[i]))
      fail(format("vertex {} has a NaN or infinite position {}", i, mesh.positions[i]));
  for (size_t i = 0; i < mesh.normals.size(); ++i)
    if (!is_finite(mesh.normals[i]))
      fail(format("vertex {} has a NaN or infinite normal {}", i, mesh.normals[i]));
  for (size_t i = 0; i < mesh.uvs.size(); ++i)
    if (!is_finite(mesh.uvs[i]))
      fail(format("vertex {} has a NaN or infinite UV {}", i, mesh.uvs[i]));
  for (size_t i = 0; i < mesh.uvs1.size(); ++i)
    if (!is_finite(mesh.uvs1[i]))
      fail(format("vertex {} has a NaN or infinite UV {}", i, mesh.uvs1[i]));
  // Indices in range.
  for (size_t i = 0; i < mesh.triangles.size(); ++i) {
    const Vec3u& t = mesh.triangles[i];
    if (t.x >= nv || t.y >= nv || t.z >= nv)
      fail(format("triangle {} has vertex index {} but the mesh has {} vertices", i,
                  std::max({t.x, t.y, t.z}), nv));
  }
}

}  // namespace nrlab
