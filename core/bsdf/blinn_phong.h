// Energy-normalized Blinn-Phong.
#pragma once

#include <string>

#include "core/bsdf/bxdf_common.h"

namespace nrlab {

/// Blinn-Phong: kd / pi + ks N(n) cos^n(theta_h), theta_h the angle of the half vector. N(n) =
/// (n + 2)(n + 4) / (8 pi (2^(-n/2) + n)) makes the specular albedo exactly ks at normal
/// incidence (the derivation in F. Giesen 2009, "Phong and Blinn-Phong normalization factors").
/// The popular (n + 8) / (8 pi) approximates it from above, by up to 7.5 % near n = 10, which
/// would break energy conservation. Conserves energy when max(kd + ks) <= 1. Two-sided.
/// Sampled by choosing a lobe in proportion to the luminances of kd and ks; the specular lobe
/// draws half vectors with density (n + 1) / (2 pi) cos^n(theta_h).
class BlinnPhongBxdf {
 public:
  BlinnPhongBxdf(const Rgb& kd, const Rgb& ks, float exponent);

  /// kd / pi plus the specular lobe, on wo's side of the surface; else 0.
  Rgb eval(const Vec3f& wo, const Vec3f& wi, TransportMode mode) const;
  /// p_d cos / pi + p_s (n + 1) / (2 pi) cos^n(theta_h) / (4 wo . h).
  float pdf(const Vec3f& wo, const Vec3f& wi, TransportMode mode) const;
  /// A lobe chosen with uc, wi from it; nullopt when the mirrored wi falls below the surface.
  std::optional<BsdfSample> sample(const Vec3f& wo, float uc, const Vec2f& u,
                                   TransportMode mode) const;
  uint32_t flags() const;
  std::string to_string() const;
  /// The normalization N(n) of the specular lobe.
  static float normalization(float exponent);

 private:
  Rgb m_kd, m_ks;
  float m_exponent;
  float m_norm;       ///< N(exponent)
  float m_p_diffuse;  ///< probability of sampling the diffuse lobe
};

}  // namespace nrlab
