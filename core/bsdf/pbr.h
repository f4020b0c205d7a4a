// The glTF 2.0 metallic-roughness material with KHR_materials_transmission and _ior.
#pragma once

#include <string>

#include "core/bsdf/bxdf_common.h"
#include "core/bsdf/dielectric.h"
#include "core/bsdf/microfacet.h"

namespace nrlab {

/// The parameters of PbrBxdf, after texture lookup.
struct PbrParams {
  Rgb base_color{0.8f};
  float metallic = 0.f;
  float roughness = 0.5f;  ///< perceptual: alpha = roughness^2
  float transmission = 0.f;
  float ior = 1.5f;
  bool thin_walled = false;
};

/// glTF metallic-roughness (glTF 2.0 appendix B), as the sum of
///   (1 - m)(1 - t) [diffuse + Schlick(F0_d) GGX]   the opaque dielectric,
///   (1 - m) t      DielectricBxdf(ior)              transmission (base colour tints it),
///   m              Schlick(base colour) GGX         the metal,
/// with m = metallic, t = transmission and F0_d = ((ior - 1) / (ior + 1))^2 (0.04 at the
/// default 1.5). Both GGX layers share one lobe whose Fresnel is Schlick with F0 = lerp(F0_d,
/// base_color, metallic) when t = 0, as in the specification.
///
/// One deliberate difference: glTF's fresnel_mix weights the diffuse base by 1 - F(v . h),
/// which reflects up to ~1.8 x the incident energy at grazing angles. Here the diffuse lobe is
///   base / pi (1 - E(cos_o)) (1 - E(cos_i)) / (1 - E_avg)
/// with E(mu) = F0_d + (1 - F0_d) S(mu) the Schlick reflectance averaged over the visible
/// normals (S from core/bsdf/schlick_average.h, an upper bound of the specular layer's albedo)
/// and E_avg its cosine-weighted average: reciprocal, with albedo exactly base (1 - E(cos_o)),
/// so a white material never reflects more than it receives. For smooth surfaces the diffuse
/// albedo is base (1 - F(cos_o)), what the Schlick coating leaves (glTF's weighting averages to
/// nearly this at normal incidence), and a white material's albedo is exactly 1; rough ones keep
/// the diffuse up to ~5 % darker (roughness 1, normal incidence), the part of the light their
/// specular layer could reflect at most.
///
/// Two-sided for the opaque lobes; the transmission lobe has an inside (below +z). Roughness
/// below the TrowbridgeReitz threshold makes the specular and transmission lobes deltas.
/// Sampling picks a lobe in proportion to estimates of their albedos from wo alone.
class PbrBxdf {
 public:
  explicit PbrBxdf(const PbrParams& params);

  /// Sum of the non-delta lobes.
  Rgb eval(const Vec3f& wo, const Vec3f& wi, TransportMode mode) const;
  /// The mixture density of the non-delta lobes, each times its selection probability.
  float pdf(const Vec3f& wo, const Vec3f& wi, TransportMode mode) const;
  /// A lobe chosen with uc, then wi from it; a delta lobe's sample carries only its own weight
  /// and probability.
  std::optional<BsdfSample> sample(const Vec3f& wo, float uc, const Vec2f& u,
                                   TransportMode mode) const;
  uint32_t flags() const;
  std::string to_string() const;
  const PbrParams& params() const { return m_params; }

 private:
  struct LobeProbabilities {
    float diffuse = 0, specular = 0, transmission = 0;
  };
  LobeProbabilities lobe_probabilities(float cos_o) const;
  /// S(mu) of the specular layer (exact for smooth surfaces).
  float schlick_average(float mu) const;
  /// Fresnel of the shared specular lobe for the cosine to the microfacet normal.
  Rgb specular_fresnel(float cos_theta) const;
  bool smooth() const { return m_distrib.effectively_smooth(); }

  PbrParams m_params;
  TrowbridgeReitz m_distrib;
  DielectricBxdf m_dielectric;
  float m_w_opaque;             ///< (1 - m)(1 - t)
  float m_w_transmit;           ///< (1 - m) t
  float m_f0;                   ///< F0 of the dielectric base
  float m_inv_one_minus_s_avg;  ///< 1 / (1 - hemispherical average of S)
};

}  // namespace nrlab
