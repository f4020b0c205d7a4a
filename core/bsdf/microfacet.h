// The Trowbridge-Reitz (GGX) microfacet distribution in the local shading frame (z up):
// normal distribution D, height-correlated Smith masking-shadowing, and sampling of the
// normals visible from a direction (Heitz 2018, "Sampling the GGX Distribution of Visible
// Normals"). Microfacet normals wm always lie in the upper hemisphere; a direction below the
// surface sees the microsurface from behind, through the same statistics (it is negated).
#pragma once

#include <string>

#include "core/math/vector.h"

namespace nrlab {

/// Trowbridge-Reitz (GGX) microfacet distribution with separate x/y roughness.
class TrowbridgeReitz {
 public:
  /// Below this alpha a microfacet lobe is treated as a perfect specular (delta) one: its
  /// peak 1 / (pi alpha^2) would exceed 3e5, float round-off of directions (~1e-7 rad) becomes
  /// visible, and no sampler can resolve it (pbrt-v4 uses the same threshold).
  static constexpr float kSmoothAlpha = 1e-3f;

  /// From perceptual roughness r in [0, 1] (clamped): alpha = r^2 (glTF, Disney).
  static TrowbridgeReitz from_roughness(float roughness);
  TrowbridgeReitz(float alpha_x, float alpha_y) : m_alpha_x(alpha_x), m_alpha_y(alpha_y) {}

  /// True when alpha is so small that the surface is treated as a perfect specular one.
  bool effectively_smooth() const { return std::max(m_alpha_x, m_alpha_y) < kSmoothAlpha; }
  /// D(wm): density of microfacet normals per unit solid angle, normalized so that
  /// integral D(wm) cos(wm) dwm = 1; 0 for wm.z <= 0. Needs !effectively_smooth().
  float d(const Vec3f& wm) const;
  /// Smith's Lambda(w), symmetric in w.z; infinite at the horizon.
  float lambda(const Vec3f& w) const;
  /// Masking G1(w) = 1 / (1 + Lambda(w)).
  float g1(const Vec3f& w) const { return 1.f / (1.f + lambda(w)); }
  /// Height-correlated masking-shadowing G(wo, wi).
  float g(const Vec3f& wo, const Vec3f& wi) const { return 1.f / (1.f + lambda(wo) + lambda(wi)); }
  /// Density of the normals visible from w: G1(w) / |cos(w)| * D(wm) * max(0, w' . wm) with
  /// w' = w, or -w when w is below the surface. Integrates to 1 over wm.
  float d(const Vec3f& w, const Vec3f& wm) const;
  /// The density sample_wm() draws from (the visible normal density).
  float pdf(const Vec3f& w, const Vec3f& wm) const { return d(w, wm); }
  /// A normal visible from direction w (w.z may be negative: -w is used), for u in [0, 1)^2.
  Vec3f sample_wm(const Vec3f& w, const Vec2f& u) const;
  float alpha_x() const { return m_alpha_x; }
  float alpha_y() const { return m_alpha_y; }
  std::string to_string() const;

 private:
  float m_alpha_x, m_alpha_y;
};

}  // namespace nrlab
