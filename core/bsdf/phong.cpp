#include "core/bsdf/phong.h"

#include "core/base/check.h"
#include "core/base/format.h"
#include "core/sampling/warp.h"

namespace nrlab {

Vec3f sample_cosine_power(const Vec2f& u, float n) {
  // Inverting the CDF 1 - cos^(n+1) gives cos = (1 - u)^(1 / (n + 1)); 1 - cos is formed with
  // expm1 so that sharp lobes (huge n, cos within 1e-7 of 1) keep their shape.
  const float one_minus_cos = -std::expm1(std::log1p(-u.x) / (n + 1));
  const float cos_t = 1 - one_minus_cos;
  const float sin_t = safe_sqrt(one_minus_cos * (2 - one_minus_cos));
  const float phi = 2 * kPi * u.y;
  return {sin_t * std::cos(phi), sin_t * std::sin(phi), cos_t};
}

float cosine_power_pdf(float c, float n) {
  return c > 0 ? (n + 1) * kInv2Pi * std::pow(c, n) : 0.f;
}

PhongBxdf::PhongBxdf(const Rgb& kd, const Rgb& ks, float exponent)
    : m_kd(kd), m_ks(ks), m_exponent(exponent) {
  NR_CHECK(exponent, >=, 0.f);
  const float ld = luminance(kd), ls = luminance(ks);
  m_p_diffuse = ld + ls > 0 ? ld / (ld + ls) : 0.f;
}

Rgb PhongBxdf::eval(const Vec3f& wo, const Vec3f& wi, TransportMode) const {
  if (!same_hemisphere(wo, wi)) return Rgb(0.f);
  const Vec3f o = to_upper(wo, wo), i = to_upper(wi, wo);
  const float cos_alpha = dot(reflect_z(o), i);
  Rgb f = m_kd * kInvPi;
  if (cos_alpha > 0)
    f += m_ks * ((m_exponent + 2) * kInv2Pi * std::pow(std::min(cos_alpha, 1.f), m_exponent));
  return f;
}

float PhongBxdf::pdf(const Vec3f& wo, const Vec3f& wi, TransportMode) const {
  if (!same_hemisphere(wo, wi)) return 0.f;
  const Vec3f o = to_upper(wo, wo), i = to_upper(wi, wo);
  const float cos_alpha = std::min(dot(reflect_z(o), i), 1.f);
  return m_p_diffuse * i.z * kInvPi + (1 - m_p_diffuse) * cosine_power_pdf(cos_alpha, m_exponent);
}

std::optional<BsdfSample> PhongBxdf::sample(const Vec3f& wo, float uc, const Vec2f& u,
                                            TransportMode mode) const {
  if (wo.z == 0 || flags() == kBxdfNone) return std::nullopt;
  const Vec3f o = to_upper(wo, wo);
  Vec3f i;
  if (uc < m_p_diffuse) {
    i = square_to_cosine_hemisphere(u);
  } else {
    // A cos^n lobe around the mirror direction.
    i = Frame::from_z(reflect_z(o)).to_world(sample_cosine_power(u, m_exponent));
  }
  if (!(i.z > 0)) return std::nullopt;
  const Vec3f wi = to_upper(i, wo);
  BsdfSample s{eval(wo, wi, mode), wi, pdf(wo, wi, mode),
               kBxdfReflection | (uc < m_p_diffuse ? kBxdfDiffuse : kBxdfGlossy), 1.f};
  if (!(s.pdf > 0)) return std::nullopt;
  return s;
}

uint32_t PhongBxdf::flags() const {
  uint32_t f = kBxdfNone;
  if (max_component(m_kd) > 0) f |= kBxdfReflection | kBxdfDiffuse;
  if (max_component(m_ks) > 0) f |= kBxdfReflection | kBxdfGlossy;
  return f;
}

std::string PhongBxdf::to_string() const {
  return format("PhongBxdf(kd {}, ks {}, exponent {})", m_kd, m_ks, m_exponent);
}

}  // namespace nrlab
