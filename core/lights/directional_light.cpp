#include "core/base/format.h"
#include "core/lights/punctual_lights.h"

namespace nrlab {

DirectionalLight::DirectionalLight(const Light& light, const SceneSphere& sphere)
    : m_wi(-normalize(light.direction)), m_irradiance(light.intensity), m_sphere(sphere) {}

Rgb DirectionalLight::power() const {
  return m_irradiance * (kPi * sqr(m_sphere.radius));
}

LightLiSample DirectionalLight::sample_li(const LightSampleContext& ctx) const {
  return delta_sample(m_irradiance, m_wi, m_sphere.far_point(ctx.p, m_wi), kInfinity);
}

std::string DirectionalLight::to_string() const {
  return format("DirectionalLight[towards the light {}, irradiance {}]", m_wi, m_irradiance);
}

}  // namespace nrlab
