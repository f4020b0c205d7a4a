// Lambertian reflection.
#pragma once

#include <string>

#include "core/bsdf/bxdf_common.h"
#include "core/sampling/warp.h"

namespace nrlab {

/// Lambertian reflection R / pi, two-sided (wo below the surface reflects below it), sampled
/// with the cosine-weighted hemisphere.
class DiffuseBxdf {
 public:
  explicit DiffuseBxdf(const Rgb& r) : m_r(r) {}

  /// R / pi when wo and wi are on one side of the surface, else 0.
  Rgb eval(const Vec3f& wo, const Vec3f& wi, TransportMode mode) const;
  /// |cos(wi)| / pi on wo's side, else 0.
  float pdf(const Vec3f& wo, const Vec3f& wi, TransportMode mode) const;
  /// A cosine-distributed wi on wo's side; nullopt for wo on the horizon.
  std::optional<BsdfSample> sample(const Vec3f& wo, float uc, const Vec2f& u,
                                   TransportMode mode) const;
  /// Diffuse reflection, or none for a black R.
  uint32_t flags() const;
  std::string to_string() const;
  const Rgb& r() const { return m_r; }

 private:
  Rgb m_r;
};

// Inline: the most common BxDF, evaluated and sampled at nearly every bounce.
inline Rgb DiffuseBxdf::eval(const Vec3f& wo, const Vec3f& wi, TransportMode) const {
  return same_hemisphere(wo, wi) ? m_r * kInvPi : Rgb(0.f);
}

inline float DiffuseBxdf::pdf(const Vec3f& wo, const Vec3f& wi, TransportMode) const {
  return same_hemisphere(wo, wi) ? std::abs(wi.z) * kInvPi : 0.f;
}

inline std::optional<BsdfSample> DiffuseBxdf::sample(const Vec3f& wo, float, const Vec2f& u,
                                                     TransportMode) const {
  if (wo.z == 0 || flags() == kBxdfNone) return std::nullopt;
  Vec3f wi = square_to_cosine_hemisphere(u);
  if (wo.z < 0) wi.z = -wi.z;
  // The disk's rim lifts to z = 0, a direction with no density and no contribution.
  if (wi.z == 0) return std::nullopt;
  return BsdfSample{m_r * kInvPi, wi, std::abs(wi.z) * kInvPi, kBxdfReflection | kBxdfDiffuse, 1.f};
}

inline uint32_t DiffuseBxdf::flags() const {
  return max_component(m_r) > 0 ? kBxdfReflection | kBxdfDiffuse : kBxdfNone;
}

}  // namespace nrlab
