// Results of EmbreeScene queries: ray hits, surface interactions and closest points.
#pragma once

#include <cstdint>
#include <string>

#include "core/math/vector.h"

namespace nrlab {

/// The closest intersection of a ray with the scene.
struct Hit {
  float t = kInfinity;    ///< ray parameter of the hit, in units of the ray's (unnormalized) d
  uint32_t instance = 0;  ///< index into Scene::instances
  uint32_t triangle = 0;  ///< index into the instance's Mesh::triangles
  /// Barycentrics of vertices 1 and 2 (Embree's convention): p = (1-u-v) p0 + u p1 + v p2.
  float u = 0, v = 0;
  /// Unit world-space geometric normal. It follows the winding (counter-clockwise is the front,
  /// Scene's convention) and transforms as a normal, so an outward-facing closed mesh stays
  /// outward under mirroring instance transforms. Not flipped towards the ray.
  Vec3f normal{0, 0, 1};

  std::string to_string() const;
};

/// Everything shading needs at a hit, with the floating-point error bound that makes spawned
/// rays free of self-intersection (pbrt-v4 section 6.8).
struct SurfaceInteraction {
  Vec3f p;  ///< world position, interpolated from the vertices with the barycentrics
  /// Conservative absolute error bound of `p`, per component: the true surface point lies in
  /// [p - p_error, p + p_error]. Includes the margin Embree's own intersector needs (see
  /// EmbreeScene::interaction()).
  Vec3f p_error;
  Vec3f n;            ///< unit geometric normal (same orientation as Hit::normal)
  Vec3f shading_n;    ///< unit interpolated vertex normal in n's hemisphere, or n
  Vec2f uv;           ///< texture coordinates, or the barycentrics (u, v) when the mesh has none
  Vec3f wo;           ///< unit direction towards the ray origin (-d normalized)
  float t = 0;        ///< the hit's ray parameter
  int material = -1;  ///< index into Scene::materials
  uint32_t instance = 0;   ///< index into Scene::instances
  uint32_t triangle = 0;   ///< index into the mesh's triangles
  bool front_face = true;  ///< the ray arrived from the side n points to (dot(d, n) < 0)

  std::string to_string() const;
};

/// The point of the scene's surface closest to a query point.
struct ClosestPoint {
  float distance = kInfinity;  ///< Euclidean world-space distance to `point`
  Vec3f point;                 ///< world-space closest point
  uint32_t instance = 0;       ///< index into Scene::instances
  uint32_t triangle = 0;       ///< index into the mesh's triangles
  Vec2f barycentrics;          ///< (u, v) of `point` on the triangle, as in Hit

  std::string to_string() const;
};

}  // namespace nrlab
