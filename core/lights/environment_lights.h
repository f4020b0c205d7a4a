// Infinite area lights around the scene (pbrt-v4's UniformInfiniteLight and
// ImageInfiniteLight): a constant radiance, or an equirectangular HDR map sampled by
// importance.
//
// Environment map conventions (Scene's Environment): in environment space +y is up and a
// direction d maps to u = 0.5 + atan2(d.x, -d.z) / (2 pi), v = acos(d.y) / pi, row 0 at the
// zenith; world_from_env rotates environment directions into the world. The radiance is
// piecewise constant per texel (a nearest lookup), times Environment::radiance. Sampling picks
// a texel with probability proportional to its luminance times its solid angle (the
// Distribution2D weight is luminance times the row's mean sin(theta)), then a direction
// uniformly by SOLID ANGLE within the texel (phi uniform, cos(theta) uniform across the row),
// not uniformly in (u, v): the density is pdf_uv / (2 pi^2 <sin theta>_row), with the row's
// mean sine where the textbook warp has the sine of the direction. The density is then
// constant per texel, proportional to its luminance (L / pdf is constant within a texel), and
// finite at the poles, where the textbook's 1 / sin(theta) is not.
#pragma once

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "core/lights/light_common.h"
#include "core/math/transform.h"
#include "core/sampling/distribution.h"
#include "core/scene/scene.h"

namespace nrlab {

/// The same radiance from every direction, sampled uniformly over the sphere (uniform rather
/// than cosine-weighted around ctx.n, so that environment_pdf(d) needs no shading point).
class ConstantEnvironment {
 public:
  /// Radiance `radiance` (validated by LightSet) around the scene's bounding sphere.
  ConstantEnvironment(const Rgb& radiance, const SceneSphere& sphere);
  /// pi r^2 * 4 pi L.
  Rgb power() const;
  /// The radiance from every direction.
  Rgb radiance() const { return m_radiance; }
  /// 1 / (4 pi).
  float pdf() const;
  /// A uniform direction on the sphere.
  LightLiSample sample_li(const LightSampleContext& ctx, const Vec2f& u) const;
  /// The radiance (for logs and test failures).
  std::string to_string() const;

 private:
  Rgb m_radiance;
  SceneSphere m_sphere;
};

/// An equirectangular environment map with importance sampling (see the file comment).
class ImageEnvironment {
 public:
  /// From an Environment of type Image whose map LightSet has validated (non-negative, finite)
  /// and whose world_from_env is a rotation.
  ImageEnvironment(const Environment& env, const SceneSphere& sphere);

  /// (u, v) in [0, 1]^2 of a unit environment-space direction, and its inverse.
  static Vec2f direction_to_uv(const Vec3f& d_env);
  static Vec3f uv_to_direction(const Vec2f& uv);

  /// pi r^2 * 4 pi <L>, <L> the solid-angle mean radiance (exact for the piecewise-constant
  /// map: texels weighted by their solid angle).
  Rgb power() const;
  /// The solid-angle mean radiance <L>.
  Rgb mean_radiance() const { return m_mean_radiance; }
  /// Radiance arriving from unit world direction `d` (along a ray escaping towards d).
  Rgb radiance(const Vec3f& d) const;
  /// The solid-angle density of sample_li() at unit world direction `d`: the texel's
  /// probability over its solid angle.
  float pdf(const Vec3f& d) const;
  /// A direction by importance; its L and pdf are radiance(wi) and pdf(wi) exactly.
  std::optional<LightLiSample> sample_li(const LightSampleContext& ctx, const Vec2f& u) const;

  /// The texel distribution (luminance times solid angle).
  const Distribution2D& distribution() const { return m_distribution; }
  /// File, size, scale and mean radiance (for logs and test failures).
  std::string to_string() const;

 private:
  /// (u, v) of a unit world direction.
  Vec2f world_to_uv(const Vec3f& d) const;
  /// The texel (x, y) containing uv: the same pieces as the distribution's.
  Vec2i texel(const Vec2f& uv) const;
  /// The environment-space direction at longitude u in [0, 1] and fraction fy in [0, 1] of
  /// row y's cos(theta) range (uniform fy: uniform by solid angle within the row).
  Vec3f texel_direction(float u, int y, float fy) const;

  std::shared_ptr<const Image> m_image;
  std::string m_file;
  Rgb m_scale;
  Transform m_world_from_env, m_env_from_world;
  SceneSphere m_sphere;
  Distribution2D m_distribution;
  std::vector<double> m_row_cos;  ///< cos(theta) at the h + 1 row boundaries
  Rgb m_mean_radiance{0.f};
};

}  // namespace nrlab
