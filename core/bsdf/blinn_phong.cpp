#include "core/bsdf/blinn_phong.h"

#include "core/base/check.h"
#include "core/base/format.h"
#include "core/bsdf/phong.h"
#include "core/sampling/warp.h"

namespace nrlab {

float BlinnPhongBxdf::normalization(float n) {
  // 1 / integral cos^n(theta / 2) cos(theta) d omega over the hemisphere (wo = normal).
  return (n + 2) * (n + 4) / (8 * kPi * (std::exp2(-n / 2) + n));
}

BlinnPhongBxdf::BlinnPhongBxdf(const Rgb& kd, const Rgb& ks, float exponent)
    : m_kd(kd), m_ks(ks), m_exponent(exponent), m_norm(normalization(exponent)) {
  NR_CHECK(exponent, >=, 0.f);
  const float ld = luminance(kd), ls = luminance(ks);
  m_p_diffuse = ld + ls > 0 ? ld / (ld + ls) : 0.f;
}

Rgb BlinnPhongBxdf::eval(const Vec3f& wo, const Vec3f& wi, TransportMode) const {
  if (!same_hemisphere(wo, wi)) return Rgb(0.f);
  const Vec3f o = to_upper(wo, wo), i = to_upper(wi, wo);
  Rgb f = m_kd * kInvPi;
  // o + i is tiny only for two grazing, nearly opposite directions (h then lies on the horizon).
  const auto h = safe_normalize(o + i);
  if (h && h->z > 0) f += m_ks * (m_norm * std::pow(std::min(h->z, 1.f), m_exponent));
  return f;
}

float BlinnPhongBxdf::pdf(const Vec3f& wo, const Vec3f& wi, TransportMode) const {
  if (!same_hemisphere(wo, wi)) return 0.f;
  const Vec3f o = to_upper(wo, wo), i = to_upper(wi, wo);
  const auto h = safe_normalize(o + i);
  // Half-vector density times the Jacobian d omega_h / d omega_i = 1 / (4 wo . h); wo . h > 0
  // for two directions of the upper hemisphere.
  const float pdf_h = h ? cosine_power_pdf(std::min(h->z, 1.f), m_exponent) : 0.f;
  const float spec = pdf_h > 0 ? pdf_h / (4 * dot(o, *h)) : 0.f;
  return m_p_diffuse * i.z * kInvPi + (1 - m_p_diffuse) * spec;
}

std::optional<BsdfSample> BlinnPhongBxdf::sample(const Vec3f& wo, float uc, const Vec2f& u,
                                                 TransportMode mode) const {
  if (wo.z == 0 || flags() == kBxdfNone) return std::nullopt;
  const Vec3f o = to_upper(wo, wo);
  Vec3f i;
  const bool diffuse = uc < m_p_diffuse;
  if (diffuse) {
    i = square_to_cosine_hemisphere(u);
  } else {
    const Vec3f h = sample_cosine_power(u, m_exponent);
    // A half vector facing away from wo reflects it into the surface.
    if (!(dot(o, h) > 0)) return std::nullopt;
    i = reflect(o, h);
  }
  if (!(i.z > 0)) return std::nullopt;
  const Vec3f wi = to_upper(i, wo);
  BsdfSample s{eval(wo, wi, mode), wi, pdf(wo, wi, mode),
               kBxdfReflection | (diffuse ? kBxdfDiffuse : kBxdfGlossy), 1.f};
  if (!(s.pdf > 0)) return std::nullopt;
  return s;
}

uint32_t BlinnPhongBxdf::flags() const {
  uint32_t f = kBxdfNone;
  if (max_component(m_kd) > 0) f |= kBxdfReflection | kBxdfDiffuse;
  if (max_component(m_ks) > 0) f |= kBxdfReflection | kBxdfGlossy;
  return f;
}

std::string BlinnPhongBxdf::to_string() const {
  return format("BlinnPhongBxdf(kd {}, ks {}, exponent {})", m_kd, m_ks, m_exponent);
}

}  // namespace nrlab
