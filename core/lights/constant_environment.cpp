#include "core/base/format.h"
#include "core/lights/environment_lights.h"
#include "core/sampling/warp.h"

namespace nrlab {

ConstantEnvironment::ConstantEnvironment(const Rgb& radiance, const SceneSphere& sphere)
    : m_radiance(radiance), m_sphere(sphere) {}

Rgb ConstantEnvironment::power() const {
  return m_radiance * (4 * kPi * kPi * sqr(m_sphere.radius));
}

float ConstantEnvironment::pdf() const {
  return kInv4Pi;
}

LightLiSample ConstantEnvironment::sample_li(const LightSampleContext& ctx, const Vec2f& u) const {
  LightLiSample s;
  s.wi = square_to_uniform_sphere(u);
  s.L = m_radiance;
  s.pdf = kInv4Pi;
  s.p_light = m_sphere.far_point(ctx.p, s.wi);
  s.distance = kInfinity;
  return s;
}

std::string ConstantEnvironment::to_string() const {
  return format("ConstantEnvironment[radiance {}]", m_radiance);
}

}  // namespace nrlab
