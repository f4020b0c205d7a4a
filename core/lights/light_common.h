// Pieces shared by the light kinds of core/lights (internal: only core/lights includes it).
#pragma once

#include <cmath>
#include <optional>
#include <string>

#include "core/lights/light.h"
#include "core/math/vector.h"

namespace nrlab {

/// The sphere around the scene's geometry. Infinite lights (directional, environment) place
/// their sample points outside it and quote their power through its radius (pbrt-v4's
/// sceneRadius); a scene without geometry gets the unit sphere at the origin.
struct SceneSphere {
  Vec3f center{0.f};
  float radius = 1.f;

  /// A point `2 radius` away from `p` along unit `wi` (outside the sphere for p inside it).
  Vec3f far_point(const Vec3f& p, const Vec3f& wi) const { return p + wi * (2 * radius); }
};

/// The scalar selection weight of an RGB power: the mean of its channels.
inline float power_weight(const Rgb& power) {
  return (power.x + power.y + power.z) / 3.f;
}

/// True when every channel is finite and non-negative (emitted quantities).
inline bool is_valid_emission(const Rgb& c) {
  return is_finite(c) && c.x >= 0 && c.y >= 0 && c.z >= 0;
}

/// True when no channel is positive (nothing is emitted).
inline bool is_black(const Rgb& c) {
  return !(c.x > 0 || c.y > 0 || c.z > 0);
}

/// A delta-light sample at distance `d` along `wi` (p_light = p + d wi).
inline LightLiSample delta_sample(const Rgb& L, const Vec3f& wi, const Vec3f& p_light,
                                  float distance) {
  LightLiSample s;
  s.L = L;
  s.wi = wi;
  s.pdf = 1.f;
  s.p_light = p_light;
  s.distance = distance;
  s.delta = true;
  return s;
}

}  // namespace nrlab
