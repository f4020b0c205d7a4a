#include "core/bsdf/dielectric.h"

#include "core/base/check.h"
#include "core/base/format.h"
#include "core/bsdf/fresnel.h"

namespace nrlab {

namespace {

/// The microfacet normal that scatters wo into wi through a solid interface.
struct SolidHalfVector {
  Vec3f wm;    ///< unit, upper hemisphere
  float etap;  ///< IOR ratio crossed (1 for reflection)
  bool reflection;
};

/// The (generalized) half vector of a solid dielectric's pair (wo, wi); nullopt for pairs no
/// microfacet connects: a direction on the horizon, or a microfacet seen from behind by wo or
/// wi (it would reflect into or refract out of the wrong side).
std::optional<SolidHalfVector> solid_half_vector(const Vec3f& wo, const Vec3f& wi, float eta) {
  const float cos_o = wo.z, cos_i = wi.z;
  if (cos_o == 0 || cos_i == 0) return std::nullopt;
  const bool reflection = same_hemisphere(wo, wi);
  const float etap = reflection ? 1.f : (cos_o > 0 ? eta : 1 / eta);
  const auto h = safe_normalize(wi * etap + wo);
  if (!h) return std::nullopt;
  const Vec3f wm = face_forward(*h, Vec3f(0, 0, 1));
  if (dot(wm, wi) * cos_i <= 0 || dot(wm, wo) * cos_o <= 0) return std::nullopt;
  return SolidHalfVector{wm, etap, reflection};
}

/// Thin slabs reflect both lobes from one microfacet: wi mirrored through the surface when it
/// is transmitted. Returns (o, i, wm) brought to the upper hemisphere; nullopt on the horizon.
struct ThinPair {
  Vec3f o, i, wm;
  bool reflection;
};
std::optional<ThinPair> thin_pair(const Vec3f& wo, const Vec3f& wi) {
  if (wo.z == 0 || wi.z == 0) return std::nullopt;
  const bool reflection = same_hemisphere(wo, wi);
  const Vec3f o = to_upper(wo, wo), i = to_upper(reflection ? wi : flip_z(wi), wo);
  const auto wm = safe_normalize(o + i);
  if (!wm) return std::nullopt;
  return ThinPair{o, i, *wm, reflection};
}

/// 0 for a value that round-off made infinite or NaN (directions at the horizon).
float finite_or_zero(float v) {
  return std::isfinite(v) ? v : 0.f;
}

}  // namespace

DielectricBxdf::DielectricBxdf(float eta, const TrowbridgeReitz& distrib, const Rgb& tint,
                               bool thin)
    : m_eta(eta), m_distrib(distrib), m_tint(tint), m_thin(thin) {
  NR_CHECK_MSG(eta > 0 && std::isfinite(eta), "dielectric IOR must be positive, got {}", eta);
}

float DielectricBxdf::reflectance(float cos_o) const {
  return m_thin ? thin_slab_reflectance(cos_o, m_eta) : fresnel_dielectric(cos_o, m_eta);
}

Rgb DielectricBxdf::eval(const Vec3f& wo, const Vec3f& wi, TransportMode mode) const {
  if (specular()) return Rgb(0.f);
  if (m_thin) {
    // Thin: the reflection lobe, split by the slab's reflectance.
    const auto p = thin_pair(wo, wi);
    if (!p) return Rgb(0.f);
    const float r = reflectance(dot(p->o, p->wm));
    const float base =
        finite_or_zero(m_distrib.d(p->wm) * m_distrib.g(p->o, p->i) / (4 * p->o.z * p->i.z));
    return p->reflection ? Rgb(r * base) : m_tint * ((1 - r) * base);
  }

  // Solid: Walter et al. 2007.
  const auto hv = solid_half_vector(wo, wi, m_eta);
  if (!hv) return Rgb(0.f);
  const float f = fresnel_dielectric(dot(wo, hv->wm), m_eta);
  const float dg = m_distrib.d(hv->wm) * m_distrib.g(wo, wi);
  if (hv->reflection) return Rgb(finite_or_zero(dg * f / std::abs(4 * wi.z * wo.z)));
  const float dot_i = dot(wi, hv->wm), dot_o = dot(wo, hv->wm);
  const float denom = sqr(dot_i + dot_o / hv->etap) * wi.z * wo.z;
  float ft = finite_or_zero(dg * (1 - f) * std::abs(dot_i * dot_o / denom));
  if (mode == TransportMode::Radiance) ft /= sqr(hv->etap);
  return m_tint * ft;
}

float DielectricBxdf::pdf(const Vec3f& wo, const Vec3f& wi, TransportMode) const {
  if (specular()) return 0.f;
  if (m_thin) {
    const auto p = thin_pair(wo, wi);
    if (!p) return 0.f;
    const float cos_m = dot(p->o, p->wm);
    const float r = reflectance(cos_m);
    // Visible normal density times the reflection's Jacobian 1 / (4 wo . wm), times the
    // probability of the lobe.
    return finite_or_zero(m_distrib.pdf(p->o, p->wm) / (4 * cos_m) * (p->reflection ? r : 1 - r));
  }

  const auto hv = solid_half_vector(wo, wi, m_eta);
  if (!hv) return 0.f;
  const float r = fresnel_dielectric(dot(wo, hv->wm), m_eta);
  const float pdf_wm = m_distrib.pdf(wo, hv->wm);
  if (hv->reflection) return finite_or_zero(pdf_wm / (4 * std::abs(dot(wo, hv->wm))) * r);
  // Refraction's Jacobian d omega_m / d omega_i.
  const float dot_i = dot(wi, hv->wm), dot_o = dot(wo, hv->wm);
  const float dwm_dwi = std::abs(dot_i) / sqr(dot_i + dot_o / hv->etap);
  return finite_or_zero(pdf_wm * dwm_dwi * (1 - r));
}

std::optional<BsdfSample> DielectricBxdf::sample_specular(const Vec3f& wo, float uc,
                                                          TransportMode mode) const {
  const float r = reflectance(wo.z), t = 1 - r;
  // Reflect with probability R / (R + T) = R.
  if (uc < r) {
    const Vec3f wi = reflect_z(wo);
    return BsdfSample{Rgb(r / std::abs(wi.z)), wi, r, kBxdfReflection | kBxdfSpecular, 1.f};
  }
  if (m_thin) {
    // Through the slab unchanged; no radiance scaling: the ray leaves into its own medium.
    const Vec3f wi = -wo;
    return BsdfSample{m_tint * (t / std::abs(wi.z)), wi, t, kBxdfTransmission | kBxdfSpecular, 1.f};
  }
  const auto refr = refract(wo, Vec3f(0, 0, 1), m_eta);
  // t > 0 here, so there is no total internal reflection except by round-off.
  if (!refr || refr->wt.z == 0) return std::nullopt;
  float ft = t / std::abs(refr->wt.z);
  if (mode == TransportMode::Radiance) ft /= sqr(refr->etap);
  return BsdfSample{m_tint * ft, refr->wt, t, kBxdfTransmission | kBxdfSpecular, refr->etap};
}

std::optional<BsdfSample> DielectricBxdf::sample(const Vec3f& wo, float uc, const Vec2f& u,
                                                 TransportMode mode) const {
  if (wo.z == 0) return std::nullopt;
  if (specular()) return sample_specular(wo, uc, mode);

  // A normal visible from wo, then reflection or transmission by its Fresnel term.
  Vec3f wi;
  uint32_t lobe;
  float etap = 1.f;
  if (m_thin) {
    const Vec3f o = to_upper(wo, wo);
    const Vec3f wm = m_distrib.sample_wm(o, u);
    const Vec3f i = reflect(o, wm);
    if (!(i.z > 0)) return std::nullopt;
    const bool reflection = uc < reflectance(dot(o, wm));
    wi = to_upper(reflection ? i : flip_z(i), wo);
    lobe = reflection ? kBxdfReflection : kBxdfTransmission;
  } else {
    const Vec3f wm = m_distrib.sample_wm(wo, u);
    if (uc < fresnel_dielectric(dot(wo, wm), m_eta)) {
      wi = reflect(wo, wm);
      if (!same_hemisphere(wo, wi)) return std::nullopt;
      lobe = kBxdfReflection;
    } else {
      const auto refr = refract(wo, wm, m_eta);
      if (!refr || same_hemisphere(wo, refr->wt) || refr->wt.z == 0) return std::nullopt;
      wi = refr->wt;
      etap = refr->etap;
      lobe = kBxdfTransmission;
    }
  }

  // Value and density from eval() and pdf(), so that they match them exactly.
  BsdfSample s{eval(wo, wi, mode), wi, pdf(wo, wi, mode), lobe | kBxdfGlossy, etap};
  if (!(s.pdf > 0)) return std::nullopt;
  return s;
}

uint32_t DielectricBxdf::flags() const {
  uint32_t f = kBxdfTransmission;
  // An index-matched interface reflects nothing.
  if (m_eta != 1) f |= kBxdfReflection;
  return f | (specular() ? kBxdfSpecular : kBxdfGlossy);
}

std::string DielectricBxdf::to_string() const {
  return format("DielectricBxdf(eta {}, {}, tint {}, {})", m_eta, m_distrib, m_tint,
                m_thin ? "thin" : "solid");
}

}  // namespace nrlab
