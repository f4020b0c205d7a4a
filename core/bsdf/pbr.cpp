#include "core/bsdf/pbr.h"

#include "core/base/format.h"
#include "core/bsdf/fresnel.h"
#include "core/bsdf/schlick_average.h"
#include "core/sampling/warp.h"

namespace nrlab {

namespace {

/// The hemispherical average of (1 - mu)^5: 2 integral (1 - mu)^5 mu dmu = 1/21.
constexpr float kSmoothSchlickAverage = 1.f / 21;

}  // namespace

PbrBxdf::PbrBxdf(const PbrParams& p)
    : m_params(p),
      m_distrib(TrowbridgeReitz::from_roughness(p.roughness)),
      m_dielectric(p.ior, m_distrib, p.base_color, p.thin_walled),
      m_w_opaque((1 - p.metallic) * (1 - p.transmission)),
      m_w_transmit((1 - p.metallic) * p.transmission),
      m_f0(dielectric_f0(p.ior)) {
  const float s_avg =
      smooth() ? kSmoothSchlickAverage : hemispherical_average_schlick_weight(p.roughness);
  m_inv_one_minus_s_avg = 1 / (1 - s_avg);
}

float PbrBxdf::schlick_average(float mu) const {
  // The delta lobe's Fresnel is exactly Schlick at cos_o; the table's first rows would be
  // a slightly different surface.
  return smooth() ? schlick_weight(mu) : average_schlick_weight(mu, m_params.roughness);
}

Rgb PbrBxdf::specular_fresnel(float cos_theta) const {
  return Rgb(m_w_opaque * fresnel_schlick(cos_theta, m_f0)) +
         fresnel_schlick(cos_theta, m_params.base_color) * m_params.metallic;
}

PbrBxdf::LobeProbabilities PbrBxdf::lobe_probabilities(float cos_o) const {
  // Albedo estimates: the diffuse lobe's is exact, the specular one's the upper bound E.
  const float s = schlick_average(cos_o);
  const Rgb& c = m_params.base_color;
  const float w_d = m_w_opaque * luminance(c) * (1 - m_f0) * (1 - s);
  const float w_s =
      m_w_opaque * (m_f0 + (1 - m_f0) * s) + m_params.metallic * luminance(c + (Rgb(1.f) - c) * s);
  const float w_t = m_w_transmit;
  const float total = w_d + w_s + w_t;
  if (!(total > 0)) return {};
  return {w_d / total, w_s / total, w_t / total};
}

Rgb PbrBxdf::eval(const Vec3f& wo, const Vec3f& wi, TransportMode mode) const {
  if (wo.z == 0 || wi.z == 0) return Rgb(0.f);
  Rgb f(0.f);
  if (same_hemisphere(wo, wi)) {
    const Vec3f o = to_upper(wo, wo), i = to_upper(wi, wo);
    // Diffuse base, coupled to the specular layer above it.
    if (m_w_opaque > 0) {
      const float coupling = (1 - m_f0) * (1 - schlick_average(o.z)) * (1 - schlick_average(i.z)) *
                             m_inv_one_minus_s_avg;
      f += m_params.base_color * (m_w_opaque * kInvPi * coupling);
    }
    // The shared GGX specular lobe.
    const auto wm = safe_normalize(o + i);
    if (!smooth() && wm) {
      const float v = m_distrib.d(*wm) * m_distrib.g(o, i) / (4 * o.z * i.z);
      if (std::isfinite(v)) f += specular_fresnel(dot(o, *wm)) * v;
    }
  }
  if (m_w_transmit > 0) f += m_dielectric.eval(wo, wi, mode) * m_w_transmit;
  return f;
}

float PbrBxdf::pdf(const Vec3f& wo, const Vec3f& wi, TransportMode mode) const {
  if (wo.z == 0 || wi.z == 0) return 0.f;
  const LobeProbabilities p = lobe_probabilities(std::abs(wo.z));
  float pdf = 0;
  if (same_hemisphere(wo, wi)) {
    const Vec3f o = to_upper(wo, wo), i = to_upper(wi, wo);
    pdf += p.diffuse * i.z * kInvPi;
    const auto wm = safe_normalize(o + i);
    if (!smooth() && p.specular > 0 && wm) {
      const float v = m_distrib.pdf(o, *wm) / (4 * dot(o, *wm));
      if (std::isfinite(v)) pdf += p.specular * v;
    }
  }
  if (p.transmission > 0) pdf += p.transmission * m_dielectric.pdf(wo, wi, mode);
  return pdf;
}

std::optional<BsdfSample> PbrBxdf::sample(const Vec3f& wo, float uc, const Vec2f& u,
                                          TransportMode mode) const {
  if (wo.z == 0) return std::nullopt;
  const LobeProbabilities p = lobe_probabilities(std::abs(wo.z));
  const Vec3f o = to_upper(wo, wo);
  Vec3f wi;
  uint32_t lobe;
  float etap = 1.f;
  if (uc < p.diffuse) {
    // 1. Diffuse: cosine-weighted.
    const Vec3f i = square_to_cosine_hemisphere(u);
    if (!(i.z > 0)) return std::nullopt;
    wi = to_upper(i, wo);
    lobe = kBxdfReflection | kBxdfDiffuse;
  } else if (uc < p.diffuse + p.specular || p.transmission == 0) {
    // 2. Specular reflection: the mirror direction, or a reflected visible normal.
    if (!(p.specular > 0)) return std::nullopt;
    if (smooth()) {
      const Vec3f w = reflect_z(wo);
      return BsdfSample{specular_fresnel(wo.z) / std::abs(w.z), w, p.specular,
                        kBxdfReflection | kBxdfSpecular, 1.f};
    }
    const Vec3f i = reflect(o, m_distrib.sample_wm(o, u));
    if (!(i.z > 0)) return std::nullopt;
    wi = to_upper(i, wo);
    lobe = kBxdfReflection | kBxdfGlossy;
  } else {
    // 3. The transmissive dielectric, with uc rescaled to [0, 1) for its own lobe choice.
    const float uc_t = std::min((uc - p.diffuse - p.specular) / p.transmission, kOneMinusEpsilon);
    auto s = m_dielectric.sample(wo, std::max(uc_t, 0.f), u, mode);
    if (!s) return std::nullopt;
    if (s->specular()) {
      s->f *= m_w_transmit;
      s->pdf *= p.transmission;
      return s;
    }
    wi = s->wi;
    lobe = s->flags;
    etap = s->eta;
  }

  // Value and density of all non-delta lobes, from eval() and pdf().
  BsdfSample s{eval(wo, wi, mode), wi, pdf(wo, wi, mode), lobe, etap};
  if (!(s.pdf > 0)) return std::nullopt;
  return s;
}

uint32_t PbrBxdf::flags() const {
  uint32_t f = kBxdfNone;
  if (m_w_opaque > 0 && max_component(m_params.base_color) > 0) f |= kBxdfReflection | kBxdfDiffuse;
  if (m_w_opaque + m_params.metallic > 0)
    f |= kBxdfReflection | (smooth() ? kBxdfSpecular : kBxdfGlossy);
  if (m_w_transmit > 0) f |= m_dielectric.flags();
  return f;
}

std::string PbrBxdf::to_string() const {
  const PbrParams& p = m_params;
  return format("PbrBxdf(base {}, metallic {}, roughness {}, transmission {}, ior {}, {})",
                p.base_color, p.metallic, p.roughness, p.transmission, p.ior,
                p.thin_walled ? "thin" : "solid");
}

}  // namespace nrlab
