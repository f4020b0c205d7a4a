// Energy-normalized modified Phong (Lafortune and Willems 1994).
#pragma once

#include <string>

#include "core/bsdf/bxdf_common.h"

namespace nrlab {

/// A direction around +z with density (n + 1) / (2 pi) cos^n(theta) over the hemisphere, for
/// u in [0, 1)^2 (the Phong lobe's sampling, shared with Blinn-Phong's half vectors).
Vec3f sample_cosine_power(const Vec2f& u, float n);
/// The density of sample_cosine_power() for cos(theta) = c: (n + 1) / (2 pi) c^n, 0 for c <= 0.
float cosine_power_pdf(float c, float n);

/// Modified Phong: kd / pi + ks (n + 2) / (2 pi) cos^n(alpha), alpha between wi and the mirror
/// direction of wo (cos clamped at 0). The normalization makes the specular albedo exactly ks
/// at normal incidence and smaller elsewhere, so the BRDF conserves energy when
/// max(kd + ks) <= 1 (not enforced: the material decides). Two-sided. Sampled by choosing the
/// diffuse or specular lobe in proportion to the luminances of kd and ks.
class PhongBxdf {
 public:
  PhongBxdf(const Rgb& kd, const Rgb& ks, float exponent);

  /// kd / pi plus the specular lobe, on wo's side of the surface; else 0.
  Rgb eval(const Vec3f& wo, const Vec3f& wi, TransportMode mode) const;
  /// The lobe mixture's density: p_d cos / pi + p_s (n + 1) / (2 pi) cos^n(alpha).
  float pdf(const Vec3f& wo, const Vec3f& wi, TransportMode mode) const;
  /// A lobe chosen with uc, wi from it; nullopt when the specular lobe's sample falls below
  /// the surface (pdf() integrates to less than 1 by as much).
  std::optional<BsdfSample> sample(const Vec3f& wo, float uc, const Vec2f& u,
                                   TransportMode mode) const;
  uint32_t flags() const;
  std::string to_string() const;

 private:
  Rgb m_kd, m_ks;
  float m_exponent;
  float m_p_diffuse;  ///< probability of sampling the diffuse lobe
};

}  // namespace nrlab
