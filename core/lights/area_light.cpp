#include "core/lights/area_light.h"

#include <cmath>

#include "core/base/check.h"
#include "core/base/format.h"
#include "core/sampling/warp.h"
#include "core/scene/texture_eval.h"

namespace nrlab {

namespace {

/// Points per side of the grid of stratified samples that estimate a textured triangle's mean
/// emission for its power (16 points: a selection weight, not a value anything integrates).
constexpr int kPowerGrid = 4;
/// A textured triangle's mean emission is at least this fraction of the texture's mean, so a
/// triangle whose 16 power samples all miss its bright texels can still be chosen (a weight of
/// 0 would make light sampling biased); small, so dark triangles of an atlas get few samples.
constexpr float kTexturePowerFloor = 1.f / 64.f;

/// Unit direction from `from` to `to`, the distance and its square.
struct DirectionTo {
  Vec3f wi;
  double dist = 0, dist2 = 0;     ///< only set by the double path (precise == true)
  float dist_f = 0, dist2_f = 0;  ///< the float path's values
  bool precise = false;           ///< computed in double precision
};

/// The direction and distance from `from` to `to`. In float where the squared distance is
/// safely inside the normal float range (every shading point a sane scene produces: one square
/// root and one division); otherwise in double precision, so that tiny and huge separations
/// neither underflow to a zero-length vector nor overflow to infinity. nullopt when the points
/// coincide.
std::optional<DirectionTo> direction_to(const Vec3f& from, const Vec3f& to) {
  const Vec3f df = to - from;
  const float len2 = dot(df, df);
  if (len2 > 1e-30f && len2 < 1e30f) {
    const float len = std::sqrt(len2);
    return DirectionTo{df * (1.f / len), 0, 0, len, len2, false};
  }
  const Vec3d d = Vec3d(to) - Vec3d(from);
  const double dist = length(d);
  if (!(dist > 0) || !std::isfinite(dist)) return std::nullopt;
  return DirectionTo{Vec3f(d / dist), dist, dist * dist, 0, 0, true};
}

/// The distance of `dir` as a float.
float distance_of(const DirectionTo& dir) {
  return dir.precise ? static_cast<float>(dir.dist) : dir.dist_f;
}

/// d^2 / (|cos| A) as a float, or 0 where it is not a usable density (cos = 0, overflow).
/// Float arithmetic unless d^2 came from the double path (large or tiny).
float solid_angle_pdf(const DirectionTo& dir, float abs_cos, float area) {
  const float pdf_f = !dir.precise
                          ? dir.dist2_f / (abs_cos * area)
                          : static_cast<float>(dir.dist2 / (static_cast<double>(abs_cos) * area));
  return std::isfinite(pdf_f) && pdf_f > 0 ? pdf_f : 0.f;
}

}  // namespace

// --- AreaEmitter -----------------------------------------------------------------------------

AreaEmitter AreaEmitter::from_material(const Scene& scene, const Material& material) {
  AreaEmitter e;
  e.radiance = material.emitted_radiance();
  e.double_sided = material.double_sided;
  if (!material.emission_texture.valid()) return e;
  NR_CHECK(static_cast<size_t>(material.emission_texture.texture), <, scene.textures.size());
  const Texture& tex = scene.textures[static_cast<size_t>(material.emission_texture.texture)];
  NR_CHECK_MSG(tex.image && !tex.image->empty(), "emission texture '{}' has no image", tex.name);
  e.texture = tex;
  e.ref = material.emission_texture;
  // The mean texel, as sample_texture() reads texels (grey for 1 and 2 channels).
  const Image& img = *tex.image;
  Vec3d sum(0.0);
  for (int y = 0; y < img.height(); ++y)
    for (int x = 0; x < img.width(); ++x) sum += Vec3d(img.rgb(x, y));
  e.texture_mean = Rgb(sum / static_cast<double>(img.pixel_count()));
  return e;
}

Rgb AreaEmitter::radiance_at(const Vec2f& uv) const {
  if (!texture) return radiance;
  return radiance * sample_texture(*texture, transform_uv(ref, uv)).xyz();
}

// --- AreaLight -------------------------------------------------------------------------------

AreaLight::AreaLight(const std::array<Vec3f, 3>& p, const Vec3f& n, float area,
                     const AreaEmitter* emitter, const TriangleUvs* uvs)
    : m_p(p), m_n(n), m_area(area), m_emitter(emitter), m_uvs(uvs) {
  NR_CHECK(m_area, >, 0.f);
  NR_CHECK_MSG(emitter != nullptr, "an area light needs an emitter");
  NR_CHECK_MSG(!emitter->texture || uvs != nullptr, "a textured area light needs its UVs");
}

std::optional<AreaLight::Geometry> AreaLight::world_geometry(const std::array<Vec3f, 3>& p_world,
                                                             bool mirrored) {
  // The cross product in double: a float one under- or overflows for tiny or huge triangles.
  const Vec3d c =
      cross(Vec3d(p_world[1]) - Vec3d(p_world[0]), Vec3d(p_world[2]) - Vec3d(p_world[0]));
  const double len = length(c);
  if (!(len > 0) || !std::isfinite(len)) return std::nullopt;
  Geometry g;
  g.p = p_world;
  g.area = static_cast<float>(0.5 * len);
  // The pdf divides by the float area: it must be a positive finite float.
  if (!(g.area > 0) || !std::isfinite(g.area)) return std::nullopt;
  // A mirroring transform reverses the world-space winding; the front stays where the
  // object-space normal, transformed as a normal, points.
  g.n = Vec3f(c / len * (mirrored ? -1.0 : 1.0));
  return g;
}

Rgb AreaLight::radiance_at_barycentrics(float b0, float b1, float b2) const {
  if (!m_uvs) return m_emitter->radiance;
  const auto& t = m_uvs->tex;
  return m_emitter->radiance_at(t[0] * b0 + t[1] * b1 + t[2] * b2);
}

Rgb AreaLight::power() const {
  Rgb mean = m_emitter->radiance;
  if (m_uvs) {
    // Mean over a stratified grid mapped onto the triangle, floored (see kTexturePowerFloor).
    Vec3d sum(0.0);
    for (int i = 0; i < kPowerGrid; ++i)
      for (int j = 0; j < kPowerGrid; ++j) {
        const Vec2f b = square_to_uniform_triangle({(static_cast<float>(i) + 0.5f) / kPowerGrid,
                                                    (static_cast<float>(j) + 0.5f) / kPowerGrid});
        sum += Vec3d(radiance_at_barycentrics(b.x, b.y, 1 - b.x - b.y));
      }
    mean = max(Rgb(sum / double(kPowerGrid * kPowerGrid)),
               m_emitter->radiance * m_emitter->texture_mean * kTexturePowerFloor);
  }
  return mean * (kPi * m_area * (m_emitter->double_sided ? 2.f : 1.f));
}

Rgb AreaLight::radiance(const Vec2f& uv_hit, const Vec3f& w) const {
  if (!m_emitter->double_sided && !(dot(m_n, w) > 0)) return Rgb(0.f);
  if (!m_uvs) return m_emitter->radiance;
  if (m_uvs->same) return m_emitter->radiance_at(uv_hit);
  // The texture reads another UV set: find the hit's barycentrics from its uv (affine in the
  // barycentrics), then interpolate the texture's UVs.
  const auto& h = m_uvs->hit;
  const Vec2f e1 = h[1] - h[0], e2 = h[2] - h[0], r = uv_hit - h[0];
  const float det = e1.x * e2.y - e1.y * e2.x;
  float b1 = 1.f / 3, b2 = 1.f / 3;  // a degenerate UV triangle tells nothing: the centroid
  if (det != 0 && std::isfinite(det)) {
    b1 = (r.x * e2.y - r.y * e2.x) / det;
    b2 = (e1.x * r.y - e1.y * r.x) / det;
  }
  return radiance_at_barycentrics(1 - b1 - b2, b1, b2);
}

std::optional<LightLiSample> AreaLight::sample_li(const LightSampleContext& ctx,
                                                  const Vec2f& u) const {
  // A uniform point of the triangle.
  const Vec2f b = square_to_uniform_triangle(u);
  // b0 + b1 < 1 for u < 1; the max only guards against the subtraction's round-off.
  const float b0 = b.x, b1 = b.y, b2 = std::max(0.f, 1 - b0 - b1);
  const Vec3f p = m_p[0] * b0 + m_p[1] * b1 + m_p[2] * b2;

  // Direction and distance; the emitting side; the density converted to solid angle.
  const auto dir = direction_to(ctx.p, p);
  if (!dir) return std::nullopt;
  const Vec3f wi = dir->wi;
  const float cos_light = -dot(m_n, wi);
  if (!m_emitter->double_sided && !(cos_light > 0)) return std::nullopt;
  const float pdf = solid_angle_pdf(*dir, std::abs(cos_light), m_area);
  if (pdf == 0) return std::nullopt;

  // The emitted radiance at the point's texture coordinates.
  const Rgb L = m_uvs ? radiance_at_barycentrics(b0, b1, b2) : m_emitter->radiance;
  if (is_black(L)) return std::nullopt;

  LightLiSample s;
  s.L = L;
  s.wi = wi;
  s.pdf = pdf;
  s.p_light = p;
  s.distance = distance_of(*dir);
  s.n_light = m_n;
  return s;
}

float AreaLight::pdf_li(const LightSampleContext& ctx, const Vec3f& p_light) const {
  const auto dir = direction_to(ctx.p, p_light);
  if (!dir) return 0.f;
  const float cos_light = -dot(m_n, dir->wi);
  if (!m_emitter->double_sided && !(cos_light > 0)) return 0.f;
  return solid_angle_pdf(*dir, std::abs(cos_light), m_area);
}

std::string AreaLight::to_string() const {
  return format("AreaLight[corners {} {} {}, n {}, area {}, L {}{}{}]", m_p[0], m_p[1], m_p[2], m_n,
                m_area, m_emitter->radiance, m_uvs ? " x texture" : "",
                m_emitter->double_sided ? ", two-sided" : ", one-sided");
}

}  // namespace nrlab
