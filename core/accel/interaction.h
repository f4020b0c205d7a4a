// Spawning rays from surface interactions without self-intersection (pbrt-v4 section 6.8.6,
// OffsetRayOrigin): the origin moves along the geometric normal by the position's error bound
// projected on the normal, to the side the new ray leaves through, and is then rounded one
// more ulp away from the surface, so it is provably off the triangle's plane.
#pragma once

#if defined(__SSE4_1__)
#include <immintrin.h>
#endif

#include "core/accel/hit.h"
#include "core/math/common.h"
#include "core/math/ray.h"

namespace nrlab {

/// Shadow rays stop this fraction short of their target (pbrt-v4's ShadowEpsilon), so a
/// target point that lies on a surface does not occlude itself.
inline constexpr float kShadowEpsilon = 1e-4f;

/// next_float_toward() of each component, bit for bit: (next_float_toward(v.x, dir.x), ...).
/// With SSE4.1, the three in one vector (a scalar next_float_toward is 15 instructions, and
/// every spawned ray rounds three coordinates).
[[gnu::always_inline]] inline Vec3f next_floats_toward(const Vec3f& v, const Vec3f& dir) {
#if defined(__SSE4_1__)
  const __m128 vv = _mm_setr_ps(v.x, v.y, v.z, 0.f);
  const __m128 dd = _mm_setr_ps(dir.x, dir.y, dir.z, 0.f);
  const __m128 zero = _mm_setzero_ps();
  const __m128i b = _mm_castps_si128(vv);
  const __m128i up = _mm_castps_si128(_mm_cmpgt_ps(dd, zero));  // lanes of all ones or zeros
  const __m128i down = _mm_castps_si128(_mm_cmplt_ps(dd, zero));
  const __m128i negative = _mm_srai_epi32(b, 31);  // v's sign bit, spread over the lane
  // One step of the magnitude up (+1) when the direction agrees with v's sign, else down (-1).
  const __m128i step = _mm_sub_epi32(
      _mm_and_si128(_mm_xor_si128(up, negative), _mm_set1_epi32(2)), _mm_set1_epi32(1));
  __m128i r = _mm_add_epi32(b, step);
  // Zeros step to the smallest denormal of the direction's sign.
  const __m128i from_zero =
      _mm_blendv_epi8(_mm_set1_epi32(static_cast<int>(0x80000001u)), _mm_set1_epi32(1), up);
  r = _mm_blendv_epi8(r, from_zero, _mm_castps_si128(_mm_cmpeq_ps(vv, zero)));
  // An infinity at the end of the direction stays: isinf(v) && (v > 0) == up.
  const __m128 magnitude = _mm_castsi128_ps(_mm_and_si128(b, _mm_set1_epi32(0x7fffffff)));
  const __m128i infinite = _mm_castps_si128(_mm_cmpeq_ps(magnitude, _mm_set1_ps(kInfinity)));
  const __m128i positive = _mm_castps_si128(_mm_cmpgt_ps(vv, zero));
  r = _mm_blendv_epi8(r, b, _mm_andnot_si128(_mm_xor_si128(positive, up), infinite));
  // No direction (zero or NaN): v as it is.
  r = _mm_blendv_epi8(b, r, _mm_or_si128(up, down));
  const __m128 f = _mm_castsi128_ps(r);
  return {_mm_cvtss_f32(f), _mm_cvtss_f32(_mm_shuffle_ps(f, f, 1)),
          _mm_cvtss_f32(_mm_shuffle_ps(f, f, 2))};
#else
  return {next_float_toward(v.x, dir.x), next_float_toward(v.y, dir.y),
          next_float_toward(v.z, dir.z)};
#endif
}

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
  // Round away from the surface, so rounding of the addition cannot pull po back; unlike
  // pbrt-v4 also on axes where the offset underflowed to 0 but the normal has a component.
  return next_floats_toward(si.p + offset, si.n * side);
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
