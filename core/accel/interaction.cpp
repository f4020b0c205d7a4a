// Surface interactions with conservative position error bounds, and error-bounded ray spawning.
#include "core/accel/interaction.h"

#include <cmath>

#include "core/accel/embree_scene_impl.h"
#include "core/base/check.h"
#include "core/base/format.h"

namespace nrlab {

namespace {

/// Margin, in ulps of the triangle's extent, for Embree's intersector: it subtracts the ray
/// origin from each vertex in float, so the plane it tests against is displaced by rounding
/// of the order of eps times the vertex-origin distances, whatever the size of p. pbrt's own
/// conservative intersector needs no such term. 32 covers the subtraction, the cross product
/// and the dot product of its Pluecker and Moeller-Trumbore tests with room for triangle
/// shape. Without it a ray spawned from an exactly representable axis-aligned plane starts
/// exactly on it, and Embree's robust mode reports that plane again at t = 0 (measured).
constexpr float kEmbreeMarginUlps = 32.f;

/// |M| x: the matrix of absolute values times a non-negative vector (linear part only).
Vec3f abs_linear(const Matrix4& m, const Vec3f& x) {
  Vec3f r;
  for (int i = 0; i < 3; ++i)
    r[i] = std::abs(m.m[i][0]) * x.x + std::abs(m.m[i][1]) * x.y + std::abs(m.m[i][2]) * x.z;
  return r;
}

/// Rounding bound of m.point(p) alone: gamma(3) per sum of three products and a translation
/// (pbrt-v4's Transform::operator()(Point3fi) without the propagated term).
Vec3f point_transform_error(const Matrix4& m, const Vec3f& p) {
  Vec3f r = abs_linear(m, abs(p));
  for (int i = 0; i < 3; ++i) r[i] = gamma(3) * (r[i] + std::abs(m.m[i][3]));
  return r;
}

}  // namespace

SurfaceInteraction EmbreeScene::interaction(const Ray& ray, const Hit& hit) const {
  const Impl& im = *m_impl;
  NR_CHECK(hit.instance, <, im.instances.size());
  const InstanceRecord& inst = im.instances[hit.instance];
  const Mesh& mesh = im.meshes[inst.mesh];
  NR_CHECK(hit.triangle, <, mesh.triangles.size());
  const GeometryRecord& g = im.geometries[static_cast<size_t>(inst.geometry)];
  const Vec3u& tri = mesh.triangles[hit.triangle];
  // Embree's barycentrics: p = b0 p0 + u p1 + v p2.
  const float b1 = hit.u, b2 = hit.v, b0 = 1.f - b1 - b2;

  // 1. Position from the vertices in the space Embree traced (world for baked geometry, object
  //    space for instances), with pbrt-v4's bound for the barycentric interpolation.
  const Vec3f p0 = g.positions[tri.x], p1 = g.positions[tri.y], p2 = g.positions[tri.z];
  const Vec3f p_local = p0 * b0 + p1 * b1 + p2 * b2;
  Vec3f err_local = (abs(p0 * b0) + abs(p1 * b1) + abs(p2 * b2)) * gamma(7);
  // 2. The margin for Embree's intersector, at the scale of the triangle around the point.
  const Vec3f extent = max(max(abs(p0 - p_local), abs(p1 - p_local)), abs(p2 - p_local));
  err_local += Vec3f(kEmbreeMarginUlps * gamma(1) * max_component(extent));
  Vec3f p = p_local, p_error = err_local;
  if (!inst.baked) {
    // 3. Instances: the transform's own rounding plus the propagated object-space bound
    //    (pbrt-v4), and the rounding of Embree's world-to-object transform of a ray origin
    //    spawned here (inverse point transform, mapped back by |M|; gamma(6) also covers
    //    Embree's own float inversion of the matrix).
    const Matrix4& m = inst.world_from_object.matrix();
    const Matrix4& m_inv = inst.world_from_object.inverse_matrix();
    p = inst.world_from_object.point(p_local);
    Vec3f err = point_transform_error(m, p_local) + abs_linear(m, err_local) * (1.f + gamma(3));
    Vec3f inv_err = abs_linear(m_inv, abs(p));
    for (int i = 0; i < 3; ++i) inv_err[i] = gamma(6) * (inv_err[i] + std::abs(m_inv.m[i][3]));
    err += abs_linear(m, inv_err) * (1.f + gamma(3));
    p_error = err;
  }

  // 4. Normals: geometric from the hit; shading interpolated, falling back to geometric.
  const Vec3f n = hit.normal;
  Vec3f shading_n = n;
  if (!mesh.normals.empty()) {
    const Vec3f ns_obj =
        mesh.normals[tri.x] * b0 + mesh.normals[tri.y] * b1 + mesh.normals[tri.z] * b2;
    Vec3f ns = inst.identity ? ns_obj : inst.world_from_object.normal(ns_obj);
    const float m = max_component(abs(ns));
    if (m > 0 && std::isfinite(m)) {
      ns = normalize(ns / m);
      // Keep shading and geometric normal in one hemisphere (BSDFs assume it); a mesh whose
      // vertex normals disagree with its winding gets them flipped, not its winding.
      shading_n = face_forward(ns, n);
    }
  }

  // 5. Texture coordinates, facing, outgoing direction. Every field written once (a default
  //    SurfaceInteraction first would store each of them twice).
  const Vec2f uv = mesh.uvs.empty()
                       ? Vec2f(b1, b2)
                       : mesh.uvs[tri.x] * b0 + mesh.uvs[tri.y] * b1 + mesh.uvs[tri.z] * b2;
  return SurfaceInteraction{.p = p,
                            .p_error = p_error,
                            .n = n,
                            .shading_n = shading_n,
                            .uv = uv,
                            .wo = unit_vector(-ray.d, Vec3f(0.f)),
                            .t = hit.t,
                            .material = mesh.material,
                            .instance = hit.instance,
                            .triangle = hit.triangle,
                            .front_face = dot(ray.d, n) < 0.f};
}

Ray spawn_ray_to(const SurfaceInteraction& from, const SurfaceInteraction& to) {
  const Vec3f o = offset_ray_origin(from, to.p - from.p);
  const Vec3f target = offset_ray_origin(to, o - to.p);
  return Ray{o, target - o, 0.f, 1.f - kShadowEpsilon};
}

// --- Printing
// --------------------------------------------------------------------------------------

std::string Hit::to_string() const {
  return format("Hit(t {}, instance {}, triangle {}, uv ({}, {}), normal {})", t, instance,
                triangle, u, v, normal);
}

std::string SurfaceInteraction::to_string() const {
  return format(
      "SurfaceInteraction(p {} +- {}, n {}, shading_n {}, uv {}, material {}, instance {}, "
      "triangle {}, {})",
      p, p_error, n, shading_n, uv, material, instance, triangle, front_face ? "front" : "back");
}

std::string ClosestPoint::to_string() const {
  return format("ClosestPoint(distance {}, point {}, instance {}, triangle {}, barycentrics {})",
                distance, point, instance, triangle, barycentrics);
}

}  // namespace nrlab
