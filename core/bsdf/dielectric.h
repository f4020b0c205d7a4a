// Smooth and rough dielectrics, solid or thin-walled.
#pragma once

#include <string>

#include "core/bsdf/bxdf_common.h"
#include "core/bsdf/microfacet.h"

namespace nrlab {

/// A dielectric interface with relative IOR eta = n_inside / n_outside, where the outside is
/// the side the shading normal (+z) points to.
///
/// Solid: reflection weighted by the Fresnel reflectance F and refraction by 1 - F, total
/// internal reflection from inside; rough surfaces use Walter et al. 2007's microfacet BTDF
/// with the generalized half vector (wo + eta' wi, eta' the IOR ratio crossed) and its
/// Jacobian |wi . wm| / (wi . wm + wo . wm / eta')^2, sampled from the normals visible from
/// wo. In TransportMode::Radiance the transmitted value is divided by eta'^2 (radiance is
/// compressed entering a denser medium); in Importance mode it is not, so there
/// R + T = 1 for a smooth interface. eta = 1 is an index-matched, invisible interface: a
/// specular pass-through.
///
/// Thin-walled: a slab with two parallel interfaces and nothing inside (glTF transmission
/// without KHR_materials_volume). Its reflectance sums the inner reflections,
/// R' = R + T^2 R / (1 - R^2); what is not reflected passes with no change of direction
/// (smooth) or as the microfacet reflection lobe mirrored through the surface (rough), and no
/// radiance scaling (the ray leaves into the medium it came from).
///
/// `tint` multiplies transmitted light (coloured glass, glTF's base colour); reflections stay
/// white. Lobes are chosen in proportion to the Fresnel terms.
class DielectricBxdf {
 public:
  DielectricBxdf(float eta, const TrowbridgeReitz& distrib, const Rgb& tint = Rgb(1.f),
                 bool thin = false);

  /// Reflection or transmission value by the sides of wo and wi; 0 for specular surfaces.
  Rgb eval(const Vec3f& wo, const Vec3f& wi, TransportMode mode) const;
  /// The density sample() draws wi with (including the lobe choice); 0 for specular surfaces.
  float pdf(const Vec3f& wo, const Vec3f& wi, TransportMode mode) const;
  /// Reflection or transmission chosen with uc; nullopt when the microfacet sample leaves on
  /// the wrong side, and for wo on the horizon.
  std::optional<BsdfSample> sample(const Vec3f& wo, float uc, const Vec2f& u,
                                   TransportMode mode) const;
  uint32_t flags() const;
  std::string to_string() const;
  /// True when the lobes are deltas (smooth, or eta = 1).
  bool specular() const { return m_eta == 1 || m_distrib.effectively_smooth(); }
  float eta() const { return m_eta; }
  bool thin() const { return m_thin; }

 private:
  std::optional<BsdfSample> sample_specular(const Vec3f& wo, float uc, TransportMode mode) const;
  /// Reflectance of the interface (or the slab, when thin) for wo . wm = cos_o.
  float reflectance(float cos_o) const;

  float m_eta;
  TrowbridgeReitz m_distrib;
  Rgb m_tint;
  bool m_thin;
};

}  // namespace nrlab
