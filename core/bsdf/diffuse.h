// Lambertian reflection.
#pragma once

#include <string>

#include "core/bsdf/bxdf_common.h"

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

}  // namespace nrlab
