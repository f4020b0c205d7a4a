#include <cmath>

#include "core/base/format.h"
#include "core/lights/punctual_lights.h"

namespace nrlab {

PointLight::PointLight(const Light& light)
    : m_position(light.position), m_intensity(light.intensity) {}

Rgb PointLight::power() const {
  return m_intensity * (4 * kPi);
}

std::optional<LightLiSample> PointLight::sample_li(const LightSampleContext& ctx) const {
  // In double: a shading point very near the light must not make 1 / d^2 overflow into a NaN
  // direction; an infinite or zero result is no sample.
  const Vec3d d = Vec3d(m_position) - Vec3d(ctx.p);
  const double d2 = length_squared(d);
  const Rgb L = m_intensity * static_cast<float>(1.0 / d2);
  if (!(d2 > 0) || !is_finite(L) || is_black(L)) return std::nullopt;
  const double dist = std::sqrt(d2);
  return delta_sample(L, Vec3f(d / dist), m_position, static_cast<float>(dist));
}

std::string PointLight::to_string() const {
  return format("PointLight[position {}, intensity {}]", m_position, m_intensity);
}

}  // namespace nrlab
