#include "core/math/transform.h"

#include "core/base/error.h"
#include "core/base/format.h"

namespace nrlab {

Transform::Transform(const Matrix4& m) : m_m(m) {
  auto inv = m.inverse();
  if (!inv)
    throw InputError(SourceLocation{}, format("transform matrix is singular or not finite: {}", m));
  m_inv = *inv;
}

Transform Transform::translate(const Vec3f& t) {
  Matrix4 m = Matrix4::identity(), inv = Matrix4::identity();
  for (int i = 0; i < 3; ++i) {
    m.m[i][3] = t[i];
    inv.m[i][3] = -t[i];
  }
  return Transform(m, inv);
}

Transform Transform::scale(const Vec3f& s) {
  if (s.x == 0 || s.y == 0 || s.z == 0 || !is_finite(s))
    throw InputError(SourceLocation{}, format("scale {} is zero or not finite", s));
  Matrix4 m = Matrix4::identity(), inv = Matrix4::identity();
  for (int i = 0; i < 3; ++i) {
    m.m[i][i] = s[i];
    inv.m[i][i] = 1.f / s[i];
  }
  return Transform(m, inv);
}

Transform Transform::rotate(float deg, const Vec3f& axis_in) {
  if (length_squared(axis_in) == 0 || !is_finite(axis_in))
    throw InputError(SourceLocation{}, format("rotation axis {} is zero or not finite", axis_in));
  Vec3f a = normalize(axis_in);
  double theta = static_cast<double>(deg) * 3.14159265358979323846 / 180.0;
  float s = static_cast<float>(std::sin(theta)), c = static_cast<float>(std::cos(theta));
  Matrix4 m = Matrix4::identity();
  // Rodrigues' formula.
  m.m[0][0] = a.x * a.x + (1 - a.x * a.x) * c;
  m.m[0][1] = a.x * a.y * (1 - c) - a.z * s;
  m.m[0][2] = a.x * a.z * (1 - c) + a.y * s;
  m.m[1][0] = a.x * a.y * (1 - c) + a.z * s;
  m.m[1][1] = a.y * a.y + (1 - a.y * a.y) * c;
  m.m[1][2] = a.y * a.z * (1 - c) - a.x * s;
  m.m[2][0] = a.x * a.z * (1 - c) - a.y * s;
  m.m[2][1] = a.y * a.z * (1 - c) + a.x * s;
  m.m[2][2] = a.z * a.z + (1 - a.z * a.z) * c;
  return Transform(m, m.transpose());
}

Transform Transform::from_quaternion(const Vec4f& q_in) {
  float n = std::sqrt(q_in.x * q_in.x + q_in.y * q_in.y + q_in.z * q_in.z + q_in.w * q_in.w);
  if (!(n > 0) || !std::isfinite(n))
    throw InputError(SourceLocation{},
                     format("rotation quaternion {} is zero or not finite", q_in));
  float x = q_in.x / n, y = q_in.y / n, z = q_in.z / n, w = q_in.w / n;
  Matrix4 m = Matrix4::identity();
  m.m[0][0] = 1 - 2 * (y * y + z * z);
  m.m[0][1] = 2 * (x * y - z * w);
  m.m[0][2] = 2 * (x * z + y * w);
  m.m[1][0] = 2 * (x * y + z * w);
  m.m[1][1] = 1 - 2 * (x * x + z * z);
  m.m[1][2] = 2 * (y * z - x * w);
  m.m[2][0] = 2 * (x * z - y * w);
  m.m[2][1] = 2 * (y * z + x * w);
  m.m[2][2] = 1 - 2 * (x * x + y * y);
  return Transform(m, m.transpose());
}

Transform Transform::look_at(const Vec3f& eye, const Vec3f& target, const Vec3f& up) {
  Vec3f forward = target - eye;
  if (length_squared(forward) == 0 || !is_finite(forward))
    throw InputError(SourceLocation{},
                     format("look_at: eye {} and target {} coincide", eye, target));
  forward = normalize(forward);
  Vec3f right = cross(forward, up);
  if (length(right) < 1e-6f * length(up))
    throw InputError(
        SourceLocation{},
        format("look_at: up vector {} is parallel to the view direction {}", up, forward));
  right = normalize(right);
  Vec3f true_up = cross(right, forward);
  // Columns: camera x = right, y = up, z = -forward (OpenGL looks down -z), translation = eye.
  Matrix4 m = Matrix4::identity();
  for (int i = 0; i < 3; ++i) {
    m.m[i][0] = right[i];
    m.m[i][1] = true_up[i];
    m.m[i][2] = -forward[i];
    m.m[i][3] = eye[i];
  }
  // The inverse of a rigid transform: transpose the rotation, rotate the negated translation.
  Matrix4 inv = Matrix4::identity();
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) inv.m[i][j] = m.m[j][i];
  for (int i = 0; i < 3; ++i)
    inv.m[i][3] = -(inv.m[i][0] * eye.x + inv.m[i][1] * eye.y + inv.m[i][2] * eye.z);
  return Transform(m, inv);
}

bool Transform::swaps_handedness() const {
  return m_m.linear().determinant() < 0;
}

}  // namespace nrlab
