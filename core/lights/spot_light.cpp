#include <cmath>

#include "core/base/format.h"
#include "core/lights/punctual_lights.h"

namespace nrlab {

SpotLight::SpotLight(const Light& light)
    : m_position(light.position),
      m_direction(normalize(light.direction)),
      m_intensity(light.intensity),
      m_cos_inner(std::cos(radians(light.inner_cone_deg))),
      m_cos_outer(std::cos(radians(light.outer_cone_deg))) {}

Rgb SpotLight::power() const {
  // 2 pi I [(1 - cos_inner) + (cos_inner - cos_outer) / 2]: the smoothstep integrates to 1/2
  // over [cos_outer, cos_inner], so the blend counts half.
  return m_intensity * (2 * kPi * (1 - 0.5f * (m_cos_inner + m_cos_outer)));
}

float SpotLight::falloff(const Vec3f& w) const {
  const float c = dot(m_direction, w);
  if (c >= m_cos_inner) return 1.f;
  if (c < m_cos_outer) return 0.f;
  // Inner == outer leaves no blend region: the test above is a hard edge, as in pbrt-v4.
  const float t = clamp((c - m_cos_outer) / (m_cos_inner - m_cos_outer), 0.f, 1.f);
  return t * t * (3 - 2 * t);
}

std::optional<LightLiSample> SpotLight::sample_li(const LightSampleContext& ctx) const {
  // As PointLight::sample_li (in double for the same reason), times the falloff.
  const Vec3d d = Vec3d(m_position) - Vec3d(ctx.p);
  const double d2 = length_squared(d);
  if (!(d2 > 0)) return std::nullopt;
  const double dist = std::sqrt(d2);
  const Vec3f wi(d / dist);
  const Rgb L = m_intensity * static_cast<float>(falloff(-wi) / d2);
  if (!is_finite(L) || is_black(L)) return std::nullopt;
  return delta_sample(L, wi, m_position, static_cast<float>(dist));
}

std::string SpotLight::to_string() const {
  return format("SpotLight[position {}, direction {}, intensity {}, cos inner {}, cos outer {}]",
                m_position, m_direction, m_intensity, m_cos_inner, m_cos_outer);
}

}  // namespace nrlab
