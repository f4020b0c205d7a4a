// Internal to core/accel: the data behind EmbreeScene, shared by its .cpp files. This is the
// only header that includes Embree's.
#pragma once

#include <memory>
#include <vector>

#include <embree3/rtcore.h>

#include "core/accel/embree_device.h"
#include "core/accel/embree_scene.h"
#include "core/scene/scene.h"

namespace nrlab {

/// One Embree triangle geometry: a baked instance (world-space vertices) or the prototype of
/// an instanced mesh (object-space vertices). Embree reads the buffers in place.
struct GeometryRecord {
  /// Vertices, plus one padding element: Embree loads the last vertex with a 16-byte read.
  std::vector<Vec3f> positions;
  /// Non-degenerate triangles, plus one padding element.
  std::vector<Vec3u> indices;
  /// Embree primitive id -> triangle index in the mesh; empty when no triangle was skipped.
  std::vector<uint32_t> prim_to_triangle;
  size_t n_degenerate = 0;

  size_t triangle_count() const { return indices.empty() ? 0 : indices.size() - 1; }
};

/// One Scene instance as built.
struct InstanceRecord {
  uint32_t mesh = 0;
  int geometry = -1;     ///< index into Impl::geometries; -1 when nothing was built
  bool baked = true;     ///< world-space vertices; otherwise an Embree instance of a prototype
  bool identity = true;  ///< world_from_object is the identity
  Transform world_from_object;
  /// +1, or -1 for a baked mirroring instance: Embree's Ng is the cross product of the
  /// world-space edges, whose direction a mirror flips relative to the transformed normal.
  float orientation = 1.f;
};

struct EmbreeScene::Impl {
  std::shared_ptr<EmbreeDevice> device;
  AccelOptions options;
  RTCScene top = nullptr;
  std::vector<RTCScene> prototypes;  ///< per mesh; nullptr unless instanced
  std::vector<Mesh> meshes;          ///< copies: attributes for interactions, winding numbers
  std::vector<GeometryRecord> geometries;
  std::vector<InstanceRecord> instances;
  Bounds3f bounds;
  float extent = 0;  ///< length of the bounds' diagonal (0 for an empty scene)
  size_t n_triangles = 0, n_degenerate = 0, n_baked = 0, n_instanced = 0;
  double build_seconds = 0;

  Impl() = default;
  Impl(const Impl&) = delete;
  Impl& operator=(const Impl&) = delete;
  ~Impl();

  /// Scene instance of an Embree hit: instances are attached with their Scene index as the
  /// top-level geometry id, both baked geometries and Embree instances.
  uint32_t instance_of(unsigned geom_id, unsigned inst_id) const {
    return inst_id != RTC_INVALID_GEOMETRY_ID ? inst_id : geom_id;
  }
  /// Mesh triangle index of Embree primitive `prim_id` of instance `inst`.
  uint32_t triangle_of(const InstanceRecord& inst, unsigned prim_id) const {
    const GeometryRecord& g = geometries[static_cast<size_t>(inst.geometry)];
    return g.prim_to_triangle.empty() ? prim_id : g.prim_to_triangle[prim_id];
  }
  /// Unit world-space geometric normal from Embree's Ng (object space for instances).
  Vec3f world_normal(const InstanceRecord& inst, const Vec3f& ng) const;
  /// World-space vertices of a triangle of an instance (transformed for Embree instances).
  void world_triangle(uint32_t instance, uint32_t triangle, Vec3f out[3]) const;
  /// A Hit from Embree's raw results.
  Hit make_hit(float t, unsigned geom_id, unsigned inst_id, unsigned prim_id, float u, float v,
               const Vec3f& ng) const;
};

// Inline: every single-ray query converts its hit (embree_queries.cpp).
inline Vec3f EmbreeScene::Impl::world_normal(const InstanceRecord& inst, const Vec3f& ng) const {
  // Normals transform with the inverse transpose; for baked geometry Ng is already world space.
  const Vec3f n = inst.baked ? ng : inst.world_from_object.normal(ng);
  // |Ng| is twice the triangle's area and may square to an overflow (huge triangles) or
  // underflow (tiny ones): unit_vector() scales those by the largest component first.
  // Degenerate triangles never reach Embree, so a zero normal needs an instance scale extreme
  // enough for the normal transform to under- or overflow. Any unit vector beats a NaN there.
  return unit_vector(n, Vec3f(0, 0, 1)) * inst.orientation;
}

inline Hit EmbreeScene::Impl::make_hit(float t, unsigned geom_id, unsigned inst_id,
                                       unsigned prim_id, float u, float v, const Vec3f& ng) const {
  Hit h;
  h.t = t;
  h.instance = instance_of(geom_id, inst_id);
  const InstanceRecord& inst = instances[h.instance];
  h.triangle = triangle_of(inst, prim_id);
  h.u = u;
  h.v = v;
  h.normal = world_normal(inst, ng);
  return h;
}

/// Per-thread buffered counts for single queries (embree_queries.cpp): an atomic add per query
/// on a counter shared by all threads costs a contended cache line each time, a sizeable part
/// of a ~150 ns ray. They reach the named counters every 256 events, at thread exit and on
/// EmbreeScene::flush_thread_counters().
void count_single_ray();
void count_single_shadow_ray();
void count_single_invalid_ray();
void count_single_point_query();
void count_single_rays(int64_t n);

/// Embree's ray from ours (mask all, no motion blur).
inline void to_embree_ray(const Ray& r, RTCRay& out) {
  out.org_x = r.o.x;
  out.org_y = r.o.y;
  out.org_z = r.o.z;
  out.tnear = r.tmin;
  out.dir_x = r.d.x;
  out.dir_y = r.d.y;
  out.dir_z = r.d.z;
  out.time = 0.f;
  out.tfar = r.tmax;
  out.mask = ~0u;
  out.id = 0;
  out.flags = 0;
}

/// Rays Embree may see: finite, non-zero direction, 0 <= tmin <= tmax (tmax may be +inf).
/// Embree is built without invalid-ray filtering, so anything else is undefined behaviour.
inline bool ray_is_traceable(const Ray& r) {
  return r.is_valid() && r.tmin >= 0.f && std::isfinite(r.tmin);
}

}  // namespace nrlab
