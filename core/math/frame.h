// An orthonormal frame (s, t, n) around a normal; local coordinates have n as +z.
#pragma once

#include "core/math/vector.h"

namespace nrlab {

struct Frame {
  Vec3f s{1, 0, 0}, t{0, 1, 0}, n{0, 0, 1};

  Frame() = default;
  Frame(const Vec3f& s_, const Vec3f& t_, const Vec3f& n_) : s(s_), t(t_), n(n_) {}

  /// A frame with `n` (unit length) as its z axis; branchless and continuous except at
  /// n.z = -1 (Duff et al. 2017, "Building an orthonormal basis, revisited").
  static Frame from_z(const Vec3f& n) {
    float sign = std::copysign(1.f, n.z);
    float a = -1.f / (sign + n.z);
    float b = n.x * n.y * a;
    return Frame(Vec3f(1.f + sign * n.x * n.x * a, sign * b, -sign * n.x),
                 Vec3f(b, sign + n.y * n.y * a, -n.y), n);
  }

  Vec3f to_local(const Vec3f& v) const { return {dot(v, s), dot(v, t), dot(v, n)}; }
  Vec3f to_world(const Vec3f& v) const { return s * v.x + t * v.y + n * v.z; }
};

// Spherical-coordinate helpers for directions in a local frame (z up).
inline float cos_theta(const Vec3f& w) {
  return w.z;
}
inline float cos2_theta(const Vec3f& w) {
  return w.z * w.z;
}
inline float abs_cos_theta(const Vec3f& w) {
  return std::abs(w.z);
}
inline float sin2_theta(const Vec3f& w) {
  return std::max(0.f, 1.f - cos2_theta(w));
}
inline float sin_theta(const Vec3f& w) {
  return std::sqrt(sin2_theta(w));
}
inline float tan_theta(const Vec3f& w) {
  return sin_theta(w) / cos_theta(w);
}
inline float cos_phi(const Vec3f& w) {
  float st = sin_theta(w);
  return st == 0 ? 1.f : clamp(w.x / st, -1.f, 1.f);
}
inline float sin_phi(const Vec3f& w) {
  float st = sin_theta(w);
  return st == 0 ? 0.f : clamp(w.y / st, -1.f, 1.f);
}
/// Direction with polar angle theta (from +z) and azimuth phi.
inline Vec3f spherical_direction(float sin_t, float cos_t, float phi) {
  return {clamp(sin_t, -1.f, 1.f) * std::cos(phi), clamp(sin_t, -1.f, 1.f) * std::sin(phi),
          clamp(cos_t, -1.f, 1.f)};
}
inline float spherical_theta(const Vec3f& v) {
  return safe_acos(v.z);
}
/// Azimuth in [0, 2 pi).
inline float spherical_phi(const Vec3f& v) {
  float p = std::atan2(v.y, v.x);
  return p < 0 ? p + 2 * kPi : p;
}

}  // namespace nrlab
