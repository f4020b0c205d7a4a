#include "core/bsdf/conductor.h"

#include "core/base/format.h"
#include "core/bsdf/fresnel.h"

namespace nrlab {

Rgb ConductorFresnel::operator()(float cos_theta) const {
  return schlick ? fresnel_schlick(cos_theta, f0) : fresnel_conductor(cos_theta, eta, k);
}

std::string ConductorFresnel::to_string() const {
  return schlick ? format("Schlick(F0 {})", f0) : format("Conductor(eta {}, k {})", eta, k);
}

Rgb ConductorBxdf::eval(const Vec3f& wo, const Vec3f& wi, TransportMode) const {
  if (!same_hemisphere(wo, wi) || m_distrib.effectively_smooth()) return Rgb(0.f);
  const Vec3f o = to_upper(wo, wo), i = to_upper(wi, wo);
  const auto wm = safe_normalize(o + i);
  if (!wm) return Rgb(0.f);
  const float f = m_distrib.d(*wm) * m_distrib.g(o, i) / (4 * o.z * i.z);
  if (!std::isfinite(f)) return Rgb(0.f);
  return m_fresnel(dot(o, *wm)) * f;
}

float ConductorBxdf::pdf(const Vec3f& wo, const Vec3f& wi, TransportMode) const {
  if (!same_hemisphere(wo, wi) || m_distrib.effectively_smooth()) return 0.f;
  const Vec3f o = to_upper(wo, wo), i = to_upper(wi, wo);
  const auto wm = safe_normalize(o + i);
  if (!wm) return 0.f;
  // Jacobian of the reflection: d omega_m / d omega_i = 1 / (4 |wo . wm|).
  const float p = m_distrib.pdf(o, *wm) / (4 * dot(o, *wm));
  return std::isfinite(p) ? p : 0.f;
}

std::optional<BsdfSample> ConductorBxdf::sample(const Vec3f& wo, float, const Vec2f& u,
                                                TransportMode mode) const {
  if (wo.z == 0) return std::nullopt;
  if (m_distrib.effectively_smooth()) {
    const Vec3f wi = reflect_z(wo);
    return BsdfSample{m_fresnel(wo.z) / std::abs(wi.z), wi, 1.f, kBxdfReflection | kBxdfSpecular,
                      1.f};
  }
  const Vec3f o = to_upper(wo, wo);
  const Vec3f i = reflect(o, m_distrib.sample_wm(o, u));
  if (!(i.z > 0)) return std::nullopt;
  const Vec3f wi = to_upper(i, wo);
  BsdfSample s{eval(wo, wi, mode), wi, pdf(wo, wi, mode), kBxdfReflection | kBxdfGlossy, 1.f};
  if (!(s.pdf > 0)) return std::nullopt;
  return s;
}

uint32_t ConductorBxdf::flags() const {
  return kBxdfReflection | (m_distrib.effectively_smooth() ? kBxdfSpecular : kBxdfGlossy);
}

std::string ConductorBxdf::to_string() const {
  return format("ConductorBxdf({}, {})", m_distrib, m_fresnel);
}

}  // namespace nrlab
