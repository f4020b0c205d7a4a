// Affine transforms with their inverse (pbrt's Transform). Named by what they map:
// `world_from_camera.point(p_camera)` gives a world-space point.
#pragma once

#include <string>

#include "core/math/matrix.h"

namespace nrlab {

class Transform {
 public:
  Transform() : m_m(Matrix4::identity()), m_inv(Matrix4::identity()) {}
  /// From a matrix; throws InputError if it is singular or not finite.
  explicit Transform(const Matrix4& m);
  Transform(const Matrix4& m, const Matrix4& inv) : m_m(m), m_inv(inv) {}

  static Transform translate(const Vec3f& t);
  static Transform scale(const Vec3f& s);
  static Transform scale(float s) { return scale(Vec3f(s)); }
  /// Rotation by `degrees` about `axis` (right-handed).
  static Transform rotate(float degrees, const Vec3f& axis);
  /// Rotation from a unit quaternion (x, y, z, w), as glTF stores it.
  static Transform from_quaternion(const Vec4f& q);
  /// world_from_camera for a camera at `eye` looking at `target`, in the OpenGL/Blender
  /// convention: camera x right, y up, looking down -z. Throws InputError when `up` is
  /// parallel to the viewing direction or eye == target.
  static Transform look_at(const Vec3f& eye, const Vec3f& target, const Vec3f& up);

  const Matrix4& matrix() const { return m_m; }
  const Matrix4& inverse_matrix() const { return m_inv; }
  Transform inverse() const { return Transform(m_inv, m_m); }
  Transform operator*(const Transform& o) const { return Transform(m_m * o.m_m, o.m_inv * m_inv); }
  bool operator==(const Transform& o) const { return m_m == o.m_m; }

  Vec3f point(const Vec3f& p) const;
  Vec3f vector(const Vec3f& v) const;
  /// Normals transform with the inverse transpose; the result is not normalized.
  Vec3f normal(const Vec3f& n) const;

  bool is_identity() const { return m_m.is_identity(); }
  /// True when the transform mirrors space (negative determinant): triangle winding flips.
  bool swaps_handedness() const;
  std::string to_string() const { return m_m.to_string(); }

 private:
  Matrix4 m_m, m_inv;
};

// Inline: ray generation, instancing and shading transform points and vectors in hot loops.
inline Vec3f Transform::point(const Vec3f& p) const {
  const auto& m = m_m.m;
  Vec3f r{m[0][0] * p.x + m[0][1] * p.y + m[0][2] * p.z + m[0][3],
          m[1][0] * p.x + m[1][1] * p.y + m[1][2] * p.z + m[1][3],
          m[2][0] * p.x + m[2][1] * p.y + m[2][2] * p.z + m[2][3]};
  float w = m[3][0] * p.x + m[3][1] * p.y + m[3][2] * p.z + m[3][3];
  return w == 1.f ? r : r / w;
}

inline Vec3f Transform::vector(const Vec3f& v) const {
  const auto& m = m_m.m;
  return {m[0][0] * v.x + m[0][1] * v.y + m[0][2] * v.z,
          m[1][0] * v.x + m[1][1] * v.y + m[1][2] * v.z,
          m[2][0] * v.x + m[2][1] * v.y + m[2][2] * v.z};
}

inline Vec3f Transform::normal(const Vec3f& n) const {
  const auto& mi = m_inv.m;
  return {mi[0][0] * n.x + mi[1][0] * n.y + mi[2][0] * n.z,
          mi[0][1] * n.x + mi[1][1] * n.y + mi[2][1] * n.z,
          mi[0][2] * n.x + mi[1][2] * n.y + mi[2][2] * n.z};
}

}  // namespace nrlab
