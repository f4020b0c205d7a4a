// Rough and smooth conductors (GGX microfacets with conductor or Schlick Fresnel).
#pragma once

#include <string>

#include "core/bsdf/bxdf_common.h"
#include "core/bsdf/microfacet.h"

namespace nrlab {

/// A conductor's Fresnel term: the exact one for a complex IOR eta + i k per channel, or
/// Schlick's approximation with a reflectance F0 at normal incidence.
struct ConductorFresnel {
  Rgb eta{1.f}, k{0.f};
  bool schlick = false;
  Rgb f0{1.f};  ///< when `schlick`

  static ConductorFresnel complex_ior(const Rgb& eta, const Rgb& k) { return {eta, k, false, {}}; }
  static ConductorFresnel from_f0(const Rgb& f0) { return {Rgb(1.f), Rgb(0.f), true, f0}; }
  /// Reflectance for the cosine between the direction and the (micro)surface normal.
  Rgb operator()(float cos_theta) const;
  std::string to_string() const;
};

/// Rough conductor: D(wm) F(wo . wm) G(wo, wi) / (4 |cos_o cos_i|) with Trowbridge-Reitz D,
/// height-correlated Smith G and wi sampled from the normals visible from wo (Heitz 2018).
/// Perfectly specular (F / |cos| at the mirror direction) when the distribution is
/// effectively smooth. Two-sided.
class ConductorBxdf {
 public:
  ConductorBxdf(const TrowbridgeReitz& distrib, const ConductorFresnel& fresnel)
      : m_distrib(distrib), m_fresnel(fresnel) {}

  /// The microfacet BRDF on wo's side; 0 across the surface and for the smooth case.
  Rgb eval(const Vec3f& wo, const Vec3f& wi, TransportMode mode) const;
  /// D_wo(wm) / (4 |wo . wm|) with wm the half vector; 0 across the surface and when smooth.
  float pdf(const Vec3f& wo, const Vec3f& wi, TransportMode mode) const;
  /// A visible normal reflected; nullopt when the reflection leaves through the surface.
  std::optional<BsdfSample> sample(const Vec3f& wo, float uc, const Vec2f& u,
                                   TransportMode mode) const;
  uint32_t flags() const;
  std::string to_string() const;

 private:
  TrowbridgeReitz m_distrib;
  ConductorFresnel m_fresnel;
};

}  // namespace nrlab
