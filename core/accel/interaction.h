// Spawning rays from surface interactions without self-intersection (pbrt-v4 section 6.8.6,
// OffsetRayOrigin): the origin moves along the geometric normal by the position's error bound
// projected on the normal, to the side the new ray leaves through, and is then rounded one
// more ulp away from the surface, so it is provably off the triangle's plane.
#pragma once

#include "core/accel/hit.h"
#include "core/math/ray.h"

namespace nrlab {

/// Shadow rays stop this fraction short of their target (pbrt-v4's ShadowEpsilon), so a
/// target point that lies on a surface does not occlude itself.
inline constexpr float kShadowEpsilon = 1e-4f;

/// The origin offset from `si.p` for a ray leaving in direction `w` (pbrt-v4's
/// OffsetRayOrigin, with the rounding applied on every axis the normal has a component on).
Vec3f offset_ray_origin(const SurfaceInteraction& si, const Vec3f& w);

/// A ray leaving the surface in direction `dir` (need not be normalized); t in [0, inf).
Ray spawn_ray(const SurfaceInteraction& si, const Vec3f& dir);

/// A ray from the surface towards `target`: d = target - origin, t in [0, 1 - kShadowEpsilon].
Ray spawn_ray_to(const SurfaceInteraction& si, const Vec3f& target);

/// A ray between two surface points, both ends offset (pbrt-v4's SpawnRayTo for two
/// interactions): t in [0, 1 - kShadowEpsilon].
Ray spawn_ray_to(const SurfaceInteraction& from, const SurfaceInteraction& to);

}  // namespace nrlab
