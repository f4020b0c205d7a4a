// The Embree BVH over a Scene's triangles, with nrlab's ray, surface, distance and
// inside/outside queries. Embree's headers stay in the .cpp files (pimpl).
//
// Instancing: a mesh placed by exactly one instance is baked into world space (no instance
// traversal); a mesh placed by several instances is built once in its own Embree scene and
// instanced with rtcSetGeometryTransform. Every result names the Scene's instance index and
// the triangle index within that instance's mesh, whichever path it took.
//
// Thread safety: construction is single-threaded (Embree builds with the device's threads);
// every query is const and may run on any number of threads at once.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <string>

#include "core/accel/accel_options.h"
#include "core/accel/hit.h"
#include "core/math/bounds.h"
#include "core/math/ray.h"

namespace nrlab {

struct Scene;
class EmbreeDevice;

/// How EmbreeScene::inside() decides whether a point is inside a closed mesh.
enum class InsideMethod {
  WindingNumber,  ///< exact generalized winding number > 0.5 (O(triangles) per query)
  RayParity,      ///< majority vote of crossing parities along fixed rays (BVH speed)
};

/// The crossings of one ray (from a point to infinity) with the surface.
struct RayCrossings {
  int crossings = 0;  ///< distinct surface crossings along the ray
  /// The ray passed within rounding distance of an edge or vertex, or two hits coincided:
  /// the parity of this ray may be wrong, so votes discard it.
  bool ambiguous = false;
};

/// The outcome of EmbreeScene::inside_by_parity().
struct InsideVote {
  bool inside = false;
  int inside_votes = 0, outside_votes = 0;  ///< unambiguous rays with odd / even crossings
  int ambiguous_rays = 0;
  bool used_winding_number = false;  ///< no clear majority: decided by the winding number
};

class EmbreeScene {
 public:
  /// Builds the BVH. Copies what the queries need, so `scene` may be destroyed afterwards.
  /// `device` defaults to EmbreeDevice::shared(). Throws InputError when an instance refers to
  /// a missing mesh or a triangle to a missing vertex, or a vertex is not finite; zero-area
  /// triangles are skipped (never reported) and counted ("embree.degenerate_triangles").
  explicit EmbreeScene(const Scene& scene, const AccelOptions& options = {},
                       std::shared_ptr<EmbreeDevice> device = nullptr);
  ~EmbreeScene();
  EmbreeScene(EmbreeScene&&) noexcept;
  EmbreeScene& operator=(EmbreeScene&&) noexcept;

  // --- Rays -------------------------------------------------------------------------------------
  // Rays that are not finite, have a zero direction, tmin < 0 or tmin > tmax never reach
  // Embree: they miss (and are not occluded) and count in "embree.invalid_rays". Counters:
  // "embree.rays" (intersect) and "embree.shadow_rays" (occluded); single-ray calls buffer
  // their counts per thread and add them every 256 rays (see flush_thread_counters()).

  /// The closest hit with t in [ray.tmin, ray.tmax], or nullopt. A ray lying in a face's plane
  /// never hits that face (Embree's determinant is 0) but may hit the faces it crosses at
  /// their shared edge; robust mode also counts hits at exactly t = tmin.
  std::optional<Hit> intersect(const Ray& ray) const;
  /// Whether anything is hit with t in [ray.tmin, ray.tmax].
  bool occluded(const Ray& ray) const;
  /// intersect() for every ray, in parallel on num_threads() threads, through
  /// options().batch_api. `coherent` tells Embree the rays are similar (camera rays in tile
  /// order); it never changes results. hits.size() must equal rays.size().
  void intersect(std::span<const Ray> rays, std::span<std::optional<Hit>> hits,
                 bool coherent = false) const;
  /// occluded() for every ray: occluded[i] is 1 or 0. Sizes must match.
  void occluded(std::span<const Ray> rays, std::span<uint8_t> occluded,
                bool coherent = false) const;
  /// Adds the calling thread's buffered single-ray counts to the named counters now.
  static void flush_thread_counters();

  // --- Surfaces ---------------------------------------------------------------------------------

  /// The surface interaction at `hit` of `ray`. The position is interpolated from the vertices
  /// (not o + t d); its error bound is pbrt-v4's (gamma(7) times the barycentric terms, plus
  /// the instance transform's rounding and that of Embree's world-to-instance transform of a
  /// spawned origin) plus a margin of 32 ulps of the triangle's extent for Embree's own
  /// intersector, whose vertex-minus-origin differences round at the scale of the triangle,
  /// not of p. Spawn rays from it with spawn_ray() / spawn_ray_to() (interaction.h).
  SurfaceInteraction interaction(const Ray& ray, const Hit& hit) const;

  // --- Distances and inside/outside -------------------------------------------------------------

  /// The closest surface point within `max_distance` of `p` (rtcPointQuery), or nullopt.
  /// Exact point-triangle distances, computed in world space in double precision, so
  /// instances with any affine transform (shear, anisotropic scale) are handled correctly.
  /// Counts "embree.point_queries" (buffered per thread like single rays).
  std::optional<ClosestPoint> closest_point(const Vec3f& p, float max_distance = kInfinity) const;

  /// Generalized winding number of instance `instance` at world point `p` (exact, O(n)).
  double winding_number(size_t instance, const Vec3f& p) const;
  /// Sum of the winding numbers of all instances.
  double winding_number(const Vec3f& p) const;

  /// Every crossing of the ray from `p` along `d` (all t >= 0) with the surface, found by
  /// repeated traversal; a primitive is counted once, and hits near edges or vertices or at
  /// coinciding t mark the ray ambiguous.
  RayCrossings count_crossings(const Vec3f& p, const Vec3f& d) const;
  /// Inside/outside of the closed surfaces by majority vote over `n_rays` (odd, >= 1) fixed,
  /// well-spread directions, discarding ambiguous rays; without a strict majority it falls
  /// back to the winding number. Use a robust scene (AccelOptions::robust) for this: it is
  /// watertight at edges. Points on the surface (distance 0) have no defined side.
  InsideVote inside_by_parity(const Vec3f& p, int n_rays = 7) const;
  /// The same vote over caller-chosen directions (tests aim them through vertices and edges).
  InsideVote inside_by_parity(const Vec3f& p, std::span<const Vec3f> directions) const;
  /// inside_by_parity(p).inside or winding_number(p) > 0.5.
  bool inside(const Vec3f& p, InsideMethod method = InsideMethod::RayParity) const;

  // --- Information ------------------------------------------------------------------------------

  const AccelOptions& options() const;
  /// Switches the batched entry point without rebuilding (benchmarks compare the two). Not
  /// thread-safe: call it only while no query runs.
  void set_batch_api(BatchApi api);
  const EmbreeDevice& device() const;
  /// World-space bounds of everything built.
  Bounds3f bounds() const;
  /// Triangles given to Embree, counting each instance (degenerate ones excluded).
  size_t triangle_count() const;
  /// Zero-area triangles skipped, counting each instance.
  size_t degenerate_triangle_count() const;
  /// Instances baked into world space / placed through an Embree instance.
  size_t baked_instance_count() const;
  size_t instanced_instance_count() const;
  /// Wall-clock seconds of the whole construction (copying, buffers, BVH commits).
  double build_seconds() const;
  std::string to_string() const;

  struct Impl;

 private:
  std::unique_ptr<Impl> m_impl;
};

}  // namespace nrlab
