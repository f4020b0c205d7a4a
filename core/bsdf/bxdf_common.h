// What every BxDF shares: lobe flags, transport mode, the sample record and local-frame
// direction helpers. The conventions are stated once, in core/bsdf/bsdf.h.
#pragma once

#include <cstdint>
#include <optional>

#include "core/math/frame.h"
#include "core/math/vector.h"

namespace nrlab {

/// Lobe kinds, combinable.
enum BxdfFlags : uint32_t {
  kBxdfNone = 0,
  kBxdfReflection = 1 << 0,
  kBxdfTransmission = 1 << 1,
  kBxdfDiffuse = 1 << 2,
  kBxdfGlossy = 1 << 3,
  kBxdfSpecular = 1 << 4,  ///< a Dirac delta lobe
};

/// Radiance: paths traced from the camera (the only mode the path tracer uses). Importance:
/// paths traced from lights; refraction then lacks the 1/eta^2 radiance scaling.
enum class TransportMode { Radiance, Importance };

struct BsdfSample {
  Rgb f{0.f};                  ///< BSDF value (for a specular lobe: its weight, see bsdf.h)
  Vec3f wi;                    ///< sampled direction (local frame for BxDFs, world for Bsdf)
  float pdf = 0.f;             ///< solid-angle density, or the lobe probability for specular lobes
  uint32_t flags = kBxdfNone;  ///< the lobe that was sampled
  float eta = 1.f;             ///< relative IOR crossed by a transmission (1 for reflection)
  bool specular() const { return (flags & kBxdfSpecular) != 0; }
  bool transmission() const { return (flags & kBxdfTransmission) != 0; }
};

// --- Local-frame helpers (z is the shading normal) -------------------------------------------

/// True when a and b lie strictly on the same side of the shading plane. Compares signs rather
/// than the product a.z * b.z, which underflows to 0 for two tiny cosines.
inline bool same_hemisphere(const Vec3f& a, const Vec3f& b) {
  return (a.z > 0 && b.z > 0) || (a.z < 0 && b.z < 0);
}

/// The mirror direction of w about the shading normal.
inline Vec3f reflect_z(const Vec3f& w) {
  return {-w.x, -w.y, w.z};
}

/// w mirrored through the shading plane (z negated): what a reflection lobe becomes when a
/// thin surface lets it through.
inline Vec3f flip_z(const Vec3f& w) {
  return {w.x, w.y, -w.z};
}

/// w in the upper hemisphere when `ref` is below it (mirrored through the shading plane):
/// reflection-only BxDFs are two-sided and evaluate the lower side as the upper one.
inline Vec3f to_upper(const Vec3f& w, const Vec3f& ref) {
  return ref.z < 0 ? flip_z(w) : w;
}

/// v / |v|, computed after scaling by the largest component so that tiny vectors (the sum
/// of two nearly opposite directions, whose squared length underflows) keep their direction;
/// nullopt for a zero or non-finite v.
inline std::optional<Vec3f> safe_normalize(const Vec3f& v) {
  const float m = max_component(abs(v));
  if (!(m > 0) || !std::isfinite(m)) return std::nullopt;
  const Vec3f s = v / m;
  return s / length(s);
}

/// The mirror direction of wo about the unit normal n: 2 (wo . n) n - wo.
inline Vec3f reflect(const Vec3f& wo, const Vec3f& n) {
  return n * (2 * dot(wo, n)) - wo;
}

struct Refraction {
  Vec3f wt;    ///< unit refracted direction, on the other side of the interface
  float etap;  ///< relative IOR crossed: n_transmitted / n_incident
};

/// Refracts wi (unit, pointing away from the interface) through the interface with unit normal
/// n, where eta = n_inside / n_outside and "outside" is the side n points to; wi may lie on
/// either side. nullopt at total internal reflection.
inline std::optional<Refraction> refract(const Vec3f& wi, Vec3f n, float eta) {
  float cos_i = dot(n, wi);
  if (cos_i < 0) {
    // Arriving from inside: the roles of the media swap.
    eta = 1 / eta;
    cos_i = -cos_i;
    n = -n;
  }
  const float sin2_i = std::max(0.f, 1 - sqr(cos_i));
  const float sin2_t = sin2_i / sqr(eta);
  if (sin2_t >= 1) return std::nullopt;
  const float cos_t = safe_sqrt(1 - sin2_t);
  const Vec3f wt = -wi / eta + n * (cos_i / eta - cos_t);
  return Refraction{wt, eta};
}

/// True when every component is finite and not negative (what eval() must return).
inline bool is_valid_value(const Rgb& f) {
  return is_finite(f) && f.x >= 0 && f.y >= 0 && f.z >= 0;
}

}  // namespace nrlab
