#include "core/bsdf/microfacet.h"

#include "core/base/format.h"
#include "core/sampling/warp.h"

namespace nrlab {

TrowbridgeReitz TrowbridgeReitz::from_roughness(float roughness) {
  // Texture-driven roughness can stray outside [0, 1]; alpha > 1 is not a glTF surface.
  const float r = std::isfinite(roughness) ? clamp(roughness, 0.f, 1.f) : 1.f;
  return {r * r, r * r};
}

float TrowbridgeReitz::d(const Vec3f& wm) const {
  if (!(wm.z > 0)) return 0.f;
  // 1 / (pi ax ay cos^4 (1 + tan^2 (cos^2 phi / ax^2 + sin^2 phi / ay^2))^2), written with the
  // unit vector's components: no tan, no division by cos, finite for every wm.
  const float e = sqr(wm.x / m_alpha_x) + sqr(wm.y / m_alpha_y) + sqr(wm.z);
  return 1.f / (kPi * m_alpha_x * m_alpha_y * sqr(e));
}

float TrowbridgeReitz::lambda(const Vec3f& w) const {
  if (w.z == 0) return kInfinity;
  // alpha^2 tan^2(theta) along w's azimuth.
  const float a2t2 = (sqr(m_alpha_x * w.x) + sqr(m_alpha_y * w.y)) / sqr(w.z);
  if (!std::isfinite(a2t2)) return kInfinity;
  // (sqrt(1 + a2t2) - 1) / 2 without the cancellation that loses small values.
  return a2t2 / (2 * (1 + std::sqrt(1 + a2t2)));
}

float TrowbridgeReitz::d(const Vec3f& w, const Vec3f& wm) const {
  const Vec3f wu = w.z < 0 ? -w : w;
  if (wu.z == 0) return 0.f;
  const float cos_m = dot(wu, wm);
  if (!(cos_m > 0)) return 0.f;
  // G1 / cos as one quotient: at grazing w, Lambda -> inf and 1 / cos -> inf together.
  const float r = d(wm) * cos_m / (wu.z * (1 + lambda(wu)));
  return std::isfinite(r) ? r : 0.f;
}

Vec3f TrowbridgeReitz::sample_wm(const Vec3f& w, const Vec2f& u) const {
  const Vec3f wu = w.z < 0 ? -w : w;
  // 1. Stretch: in the configuration with alpha = 1 the visible normals are those of a
  //    hemisphere, whose projection onto the plane normal to wh is easy to sample.
  Vec3f wh = normalize(Vec3f(m_alpha_x * wu.x, m_alpha_y * wu.y, wu.z));
  // 2. A basis (t1, t2, wh); t1 is horizontal, arbitrary when wh is the pole.
  const float len2 = sqr(wh.x) + sqr(wh.y);
  const Vec3f t1 = len2 > 0 ? Vec3f(-wh.y, wh.x, 0) / std::sqrt(len2) : Vec3f(1, 0, 0);
  const Vec3f t2 = cross(wh, t1);
  // 3. A uniform disk point, its half on the far side squeezed onto the visible part of the
  //    projected hemisphere (an ellipse boundary at height wh.z).
  Vec2f p = square_to_uniform_disk_concentric(u);
  const float h = safe_sqrt(1 - sqr(p.x));
  const float s = 0.5f * (1 + wh.z);
  p.y = (1 - s) * h + s * p.y;
  // 4. Lift onto the hemisphere and unstretch. The z clamp keeps a normal that round-off
  //    put on or below the horizon (grazing w) strictly above it, where D is defined.
  const float pz = safe_sqrt(1 - sqr(p.x) - sqr(p.y));
  const Vec3f nh = t1 * p.x + t2 * p.y + wh * pz;
  return normalize(Vec3f(m_alpha_x * nh.x, m_alpha_y * nh.y, std::max(1e-6f, nh.z)));
}

std::string TrowbridgeReitz::to_string() const {
  return format("TrowbridgeReitz(alpha {} x {})", m_alpha_x, m_alpha_y);
}

}  // namespace nrlab
