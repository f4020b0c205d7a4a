// Delta lights (pbrt-v4's PointLight, SpotLight, DistantLight): reachable only by light
// sampling, with pdf 1 and `delta` set; pdf_li() is 0 for them.
#pragma once

#include <optional>
#include <string>

#include "core/lights/light_common.h"
#include "core/scene/scene.h"

namespace nrlab {

/// An isotropic point light of radiant intensity I (W/sr).
class PointLight {
 public:
  /// From a Scene light of type Point (validated by LightSet).
  explicit PointLight(const Light& light);
  /// 4 pi I.
  Rgb power() const;
  /// L = I / d^2 towards the light; nullopt when ctx.p is the light's position.
  std::optional<LightLiSample> sample_li(const LightSampleContext& ctx) const;
  /// Position and intensity (for logs and test failures).
  std::string to_string() const;

 private:
  Vec3f m_position;
  Rgb m_intensity;
};

/// A point light limited to a cone around `direction`: full intensity within the inner
/// half-angle, none outside the outer one, and a smoothstep in cos(theta) between (pbrt-v4).
class SpotLight {
 public:
  /// From a Scene light of type Spot (validated by LightSet: 0 <= inner <= outer <= 180).
  explicit SpotLight(const Light& light);
  /// 2 pi I (1 - (cos_inner + cos_outer) / 2): the exact integral of I times falloff().
  Rgb power() const;
  /// The falloff for a unit direction `w` leaving the light: 1 inside the inner cone, 0
  /// outside the outer one, smoothstep((cos - cos_outer) / (cos_inner - cos_outer)) between.
  float falloff(const Vec3f& w) const;
  /// L = I falloff / d^2; nullopt at the light's position and outside the outer cone.
  std::optional<LightLiSample> sample_li(const LightSampleContext& ctx) const;
  /// Position, direction, intensity and cone cosines (for logs and test failures).
  std::string to_string() const;

 private:
  Vec3f m_position;
  Vec3f m_direction;  ///< unit, the direction light travels
  Rgb m_intensity;
  float m_cos_inner, m_cos_outer;
};

/// A light at infinity arriving from one direction with irradiance E (W/m^2) on a surface
/// perpendicular to it.
class DirectionalLight {
 public:
  /// From a Scene light of type Directional (validated by LightSet).
  DirectionalLight(const Light& light, const SceneSphere& sphere);
  /// pi r^2 E: the power crossing the scene's bounding sphere's disk.
  Rgb power() const;
  /// L = E from -direction, p_light outside the scene, distance infinite.
  LightLiSample sample_li(const LightSampleContext& ctx) const;
  /// Direction towards the light and irradiance (for logs and test failures).
  std::string to_string() const;

 private:
  Vec3f m_wi;  ///< unit, towards the light: minus the direction light travels
  Rgb m_irradiance;
  SceneSphere m_sphere;
};

}  // namespace nrlab
