// Spawning rays from surface interactions without self-intersection (pbrt-v4 section 6.8.6,
// OffsetRayOrigin): the origin moves along the geometric normal by the position's error bound
// projected on the normal, to the side the new ray leaves through, and is then rounded one
// more ulp away from the surface, so it is provably off the triangle's plane.
#pragma once

#include "core/accel/hit.h"
#include "core/math/common.h"
#include "core/math/ray.h"

namespace nrlab {

/// Shadow rays stop this fraction short of their target (pbrt-v4's ShadowEpsilon), so a
/// target point that lies on a surface does not occlude itself.
inline constexpr float kShadowEpsilon = 1e-4f;

/// The origin offset from `si.p` for a ray leaving in direction `w` (pbrt-v4's
/// OffsetRayOrigin, with the rounding applied on every axis the normal has a component on).
/// Inline, with the spawns below: the path tracer spawns two rays per bounce, and a Ray
/// returned from an out-of-line call is stored field by field and reloaded whole, which the
/// CPU cannot forward (a stall per spawn).
[[gnu::always_inline]] inline Vec3f offset_ray_origin(const SurfaceInteraction& si, const Vec3f& w) {
  // The error box projected on the normal: the distance that surely clears the true plane.
  const float d = dot(abs(si.n), si.p_error);
  Vec3f offset = si.n * d;
  const float side = dot(w, si.n) < 0.f ? -1.f : 1.f;
  offset *= side;
  Vec3f po = si.p + offset;
  // Round away from the surface, so rounding of the addition cannot pull po back; unlike
  // pbrt-v4 also on axes where the offset underflowed to 0 but the normal has a component.
  for (int i = 0; i < 3; ++i) po[i] = next_float_toward(po[i], side * si.n[i]);
  return po;
}

/// A ray leaving the surface in direction `dir` (need not be normalized); t in [0, inf).
[[gnu::always_inline]] inline Ray spawn_ray(const SurfaceInteraction& si, const Vec3f& dir) {
  return Ray{offset_ray_origin(si, dir), dir, 0.f, kInfinity};
}

/// A ray from the surface towards `target`: d = target - origin, t in [0, 1 - kShadowEpsilon].
[[gnu::always_inline]] inline Ray spawn_ray_to(const SurfaceInteraction& si, const Vec3f& target) {
  const Vec3f o = offset_ray_origin(si, target - si.p);
  return Ray{o, target - o, 0.f, 1.f - kShadowEpsilon};
}

/// A ray between two surface points, both ends offset (pbrt-v4's SpawnRayTo for two
/// interactions): t in [0, 1 - kShadowEpsilon].
Ray spawn_ray_to(const SurfaceInteraction& from, const SurfaceInteraction& to);

}  // namespace nrlab
