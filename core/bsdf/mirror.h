// A perfect mirror.
#pragma once

#include <string>

#include "core/bsdf/bxdf_common.h"

namespace nrlab {

/// Perfect specular reflection tinted by R (no Fresnel), two-sided. Only sample() gives light.
class MirrorBxdf {
 public:
  explicit MirrorBxdf(const Rgb& r) : m_r(r) {}

  /// 0: a delta lobe has no value at a given pair of directions.
  Rgb eval(const Vec3f& wo, const Vec3f& wi, TransportMode mode) const;
  /// 0: a delta lobe has no density.
  float pdf(const Vec3f& wo, const Vec3f& wi, TransportMode mode) const;
  /// The mirror direction with f = R / |cos|, pdf 1; nullopt for wo on the horizon.
  std::optional<BsdfSample> sample(const Vec3f& wo, float uc, const Vec2f& u,
                                   TransportMode mode) const;
  uint32_t flags() const;
  std::string to_string() const;

 private:
  Rgb m_r;
};

}  // namespace nrlab
