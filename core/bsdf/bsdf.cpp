#include "core/bsdf/bsdf.h"

#include "core/accel/hit.h"
#include "core/base/check.h"
#include "core/base/format.h"
#include "core/base/stats.h"
#include "core/bsdf/normal_map.h"
#include "core/scene/scene.h"
#include "core/scene/texture_eval.h"

namespace nrlab {

namespace {

/// Counts BxDF results that were NaN, infinite or negative and were replaced by zero (a bug
/// if it is ever non-zero; runs report it).
Counter& invalid_values() {
  static Counter& c = counter("bsdf.invalid_values");
  return c;
}

/// A [0, 1] parameter from a texture: clamped, NaN as 0.
float unit_param(float v) {
  return std::isfinite(v) ? clamp(v, 0.f, 1.f) : 0.f;
}

/// A colour from a texture: negative and non-finite channels as 0.
Rgb color_param(const Rgb& c) {
  Rgb r;
  for (int i = 0; i < 3; ++i) r[i] = std::isfinite(c[i]) ? std::max(c[i], 0.f) : 0.f;
  return r;
}

TrowbridgeReitz distribution(const Scene& scene, const Material& m, const Vec2f& uv) {
  return TrowbridgeReitz::from_roughness(unit_param(eval_roughness(scene, m, uv)));
}

}  // namespace

Bxdf make_bxdf(const Scene& scene, const Material& m, const Vec2f& uv) {
  switch (m.type) {
    case MaterialType::Diffuse:
      return DiffuseBxdf(color_param(eval_base_color(scene, m, uv)));
    case MaterialType::Phong:
      return PhongBxdf(color_param(eval_base_color(scene, m, uv)), color_param(m.specular),
                       m.exponent);
    case MaterialType::BlinnPhong:
      return BlinnPhongBxdf(color_param(eval_base_color(scene, m, uv)), color_param(m.specular),
                            m.exponent);
    case MaterialType::Conductor:
      return ConductorBxdf(
          distribution(scene, m, uv),
          m.use_schlick ? ConductorFresnel::from_f0(color_param(eval_base_color(scene, m, uv)))
                        : ConductorFresnel::complex_ior(m.eta, m.k));
    case MaterialType::Dielectric:
      return DielectricBxdf(m.ior, distribution(scene, m, uv),
                            color_param(eval_base_color(scene, m, uv)), m.thin_walled);
    case MaterialType::Mirror:
      return MirrorBxdf(color_param(eval_base_color(scene, m, uv)));
    case MaterialType::Pbr: {
      PbrParams p;
      p.base_color = color_param(eval_base_color(scene, m, uv));
      p.metallic = unit_param(eval_metallic(scene, m, uv));
      p.roughness = unit_param(eval_roughness(scene, m, uv));
      p.transmission = unit_param(eval_scalar(scene, m.transmission_texture, m.transmission, uv));
      p.ior = m.ior;
      p.thin_walled = m.thin_walled;
      return PbrBxdf(p);
    }
  }
  throw InternalError(
      format("material '{}' has an unknown type {}", m.name, static_cast<int>(m.type)));
}

Rgb eval(const Bxdf& bxdf, const Vec3f& wo, const Vec3f& wi, TransportMode mode) {
  return std::visit([&](const auto& b) { return b.eval(wo, wi, mode); }, bxdf);
}

float pdf(const Bxdf& bxdf, const Vec3f& wo, const Vec3f& wi, TransportMode mode) {
  return std::visit([&](const auto& b) { return b.pdf(wo, wi, mode); }, bxdf);
}

std::optional<BsdfSample> sample(const Bxdf& bxdf, const Vec3f& wo, float uc, const Vec2f& u,
                                 TransportMode mode) {
  return std::visit([&](const auto& b) { return b.sample(wo, uc, u, mode); }, bxdf);
}

bool bxdf_is_constant(const Material& m) {
  // Exactly the references make_bxdf() evaluates at uv.
  return !m.base_color_texture.valid() && !m.roughness_texture.valid() &&
         !m.metallic_texture.valid() && !m.transmission_texture.valid();
}

uint32_t flags(const Bxdf& bxdf) {
  return std::visit([](const auto& b) { return b.flags(); }, bxdf);
}

std::string to_string(const Bxdf& bxdf) {
  return std::visit([](const auto& b) { return b.to_string(); }, bxdf);
}

// --- Bsdf ----------------------------------------------------------------------------------------

const Material& material_of(const Scene& scene, const SurfaceInteraction& si) {
  static const Material kDefault;
  if (si.material < 0 || static_cast<size_t>(si.material) >= scene.materials.size())
    return kDefault;
  return scene.materials[static_cast<size_t>(si.material)];
}

Bsdf::Bsdf(const Scene& scene, const SurfaceInteraction& si)
    : m_bxdf(make_bxdf(scene, material_of(scene, si), si.uv)) {
  init_frame(scene, si, material_of(scene, si));
}

Bsdf::Bsdf(const Scene& scene, const SurfaceInteraction& si, const Material& material,
           const Bxdf& bxdf)
    : m_bxdf(bxdf) {
  init_frame(scene, si, material);
}

void Bsdf::init_frame(const Scene& scene, const SurfaceInteraction& si, const Material& material) {
  init_frame(si);
  if (material.normal_texture.valid())
    if (auto mapped = normal_mapped_normal(scene, material, si)) m_shading = Frame::from_z(*mapped);
}

Bsdf::Bsdf(const Bxdf& bxdf, const Frame& shading, const Vec3f& geometric_normal)
    : m_bxdf(bxdf), m_shading(shading), m_ng(geometric_normal) {}

Rgb Bsdf::f(const Vec3f& wo, const Vec3f& wi, TransportMode mode) const {
  const Vec3f wo_l = m_shading.to_local(wo), wi_l = m_shading.to_local(wi);
  if (!consistent(wo, wi, wo_l, wi_l)) return Rgb(0.f);
  const Rgb v = nrlab::eval(m_bxdf, wo_l, wi_l, mode);
  if (!is_valid_value(v)) {
    invalid_values().add();
    return Rgb(0.f);
  }
  return v;
}

float Bsdf::pdf(const Vec3f& wo, const Vec3f& wi, TransportMode mode) const {
  const Vec3f wo_l = m_shading.to_local(wo), wi_l = m_shading.to_local(wi);
  if (!consistent(wo, wi, wo_l, wi_l)) return 0.f;
  const float p = nrlab::pdf(m_bxdf, wo_l, wi_l, mode);
  if (!std::isfinite(p) || p < 0) {
    invalid_values().add();
    return 0.f;
  }
  return p;
}

Bsdf::Eval Bsdf::eval(const Vec3f& wo, const Vec3f& wi, TransportMode mode) const {
  const Vec3f wo_l = m_shading.to_local(wo), wi_l = m_shading.to_local(wi);
  if (!consistent(wo, wi, wo_l, wi_l)) return {};
  Eval e;
  // As f() and pdf(): each invalid value is counted and replaced by 0 on its own.
  e.f = nrlab::eval(m_bxdf, wo_l, wi_l, mode);
  if (!is_valid_value(e.f)) {
    invalid_values().add();
    e.f = Rgb(0.f);
  }
  e.pdf = nrlab::pdf(m_bxdf, wo_l, wi_l, mode);
  if (!std::isfinite(e.pdf) || e.pdf < 0) {
    invalid_values().add();
    e.pdf = 0.f;
  }
  return e;
}

std::optional<BsdfSample> Bsdf::sample(const Vec3f& wo, float uc, const Vec2f& u,
                                       TransportMode mode) const {
  const Vec3f wo_l = m_shading.to_local(wo);
  if (wo_l.z == 0 || dot(wo, m_ng) == 0) return std::nullopt;
  auto s = nrlab::sample(m_bxdf, wo_l, uc, u, mode);
  if (!s) return std::nullopt;
  const Vec3f wi = m_shading.to_world(s->wi);
  if (!consistent(wo, wi, wo_l, s->wi)) return std::nullopt;
  if (!is_valid_value(s->f) || !std::isfinite(s->pdf) || !(s->pdf > 0)) {
    if (!is_valid_value(s->f) || !std::isfinite(s->pdf) || s->pdf < 0) invalid_values().add();
    return std::nullopt;
  }
  if (max_component(s->f) == 0) return std::nullopt;
  // A fresh record rather than s with wi replaced: storing wi's three floats into s and
  // copying s out reloads them as one wide word, which the CPU cannot forward (a stall on
  // every bounce).
  return BsdfSample{s->f, wi, s->pdf, s->flags, s->eta};
}

uint32_t Bsdf::flags() const {
  return nrlab::flags(m_bxdf);
}

std::string Bsdf::to_string() const {
  return format("Bsdf({}, shading normal {}, geometric normal {})", nrlab::to_string(m_bxdf),
                m_shading.n, m_ng);
}

}  // namespace nrlab
