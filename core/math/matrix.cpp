#include "core/math/matrix.h"

#include <cmath>
#include <sstream>

namespace nrlab {

Matrix3 Matrix3::identity() {
  Matrix3 r;
  for (int i = 0; i < 3; ++i) r.m[i][i] = 1.f;
  return r;
}

Matrix3 Matrix3::from_columns(const Vec3f& c0, const Vec3f& c1, const Vec3f& c2) {
  Matrix3 r;
  for (int i = 0; i < 3; ++i) {
    r.m[i][0] = c0[i];
    r.m[i][1] = c1[i];
    r.m[i][2] = c2[i];
  }
  return r;
}

Vec3f Matrix3::operator*(const Vec3f& v) const {
  return {m[0][0] * v.x + m[0][1] * v.y + m[0][2] * v.z,
          m[1][0] * v.x + m[1][1] * v.y + m[1][2] * v.z,
          m[2][0] * v.x + m[2][1] * v.y + m[2][2] * v.z};
}

Matrix3 Matrix3::operator*(const Matrix3& o) const {
  Matrix3 r;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      double s = 0;
      for (int k = 0; k < 3; ++k) s += static_cast<double>(m[i][k]) * o.m[k][j];
      r.m[i][j] = static_cast<float>(s);
    }
  return r;
}

Matrix3 Matrix3::transpose() const {
  Matrix3 r;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) r.m[i][j] = m[j][i];
  return r;
}

float Matrix3::determinant() const {
  double a = m[0][0], b = m[0][1], c = m[0][2], d = m[1][0], e = m[1][1], f = m[1][2], g = m[2][0],
         h = m[2][1], i = m[2][2];
  return static_cast<float>(a * (e * i - f * h) - b * (d * i - f * g) + c * (d * h - e * g));
}

std::optional<Matrix3> Matrix3::inverse() const {
  double a = m[0][0], b = m[0][1], c = m[0][2], d = m[1][0], e = m[1][1], f = m[1][2], g = m[2][0],
         h = m[2][1], i = m[2][2];
  double det = a * (e * i - f * h) - b * (d * i - f * g) + c * (d * h - e * g);
  if (det == 0 || !std::isfinite(det)) return std::nullopt;
  double inv = 1.0 / det;
  Matrix3 r;
  r.m[0][0] = static_cast<float>((e * i - f * h) * inv);
  r.m[0][1] = static_cast<float>((c * h - b * i) * inv);
  r.m[0][2] = static_cast<float>((b * f - c * e) * inv);
  r.m[1][0] = static_cast<float>((f * g - d * i) * inv);
  r.m[1][1] = static_cast<float>((a * i - c * g) * inv);
  r.m[1][2] = static_cast<float>((c * d - a * f) * inv);
  r.m[2][0] = static_cast<float>((d * h - e * g) * inv);
  r.m[2][1] = static_cast<float>((b * g - a * h) * inv);
  r.m[2][2] = static_cast<float>((a * e - b * d) * inv);
  return r;
}

std::string Matrix3::to_string() const {
  std::ostringstream os;
  os << '[';
  for (int i = 0; i < 3; ++i)
    os << (i ? ", " : "") << '[' << m[i][0] << ", " << m[i][1] << ", " << m[i][2] << ']';
  os << ']';
  return os.str();
}

Matrix4 Matrix4::identity() {
  Matrix4 r;
  for (int i = 0; i < 4; ++i) r.m[i][i] = 1.f;
  return r;
}

Matrix4 Matrix4::from_rows(const std::array<float, 16>& v) {
  Matrix4 r;
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j) r.m[i][j] = v[static_cast<size_t>(i * 4 + j)];
  return r;
}

Matrix4 Matrix4::from_columns(const std::array<float, 16>& v) {
  return from_rows(v).transpose();
}

Matrix4 Matrix4::from_linear(const Matrix3& l, const Vec3f& t) {
  Matrix4 r = identity();
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) r.m[i][j] = l.m[i][j];
    r.m[i][3] = t[i];
  }
  return r;
}

Matrix4 Matrix4::operator*(const Matrix4& o) const {
  Matrix4 r;
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j) {
      double s = 0;
      for (int k = 0; k < 4; ++k) s += static_cast<double>(m[i][k]) * o.m[k][j];
      r.m[i][j] = static_cast<float>(s);
    }
  return r;
}

Vec4f Matrix4::operator*(const Vec4f& v) const {
  Vec4f r;
  for (int i = 0; i < 4; ++i) r[i] = m[i][0] * v.x + m[i][1] * v.y + m[i][2] * v.z + m[i][3] * v.w;
  return r;
}

Matrix4 Matrix4::transpose() const {
  Matrix4 r;
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j) r.m[i][j] = m[j][i];
  return r;
}

std::optional<Matrix4> Matrix4::inverse() const {
  // Gauss-Jordan elimination with partial pivoting, in double precision.
  double a[4][8];
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j) {
      a[i][j] = m[i][j];
      a[i][j + 4] = i == j ? 1.0 : 0.0;
    }
  for (int c = 0; c < 4; ++c) {
    int pivot = c;
    for (int r = c + 1; r < 4; ++r)
      if (std::fabs(a[r][c]) > std::fabs(a[pivot][c])) pivot = r;
    if (a[pivot][c] == 0.0 || !std::isfinite(a[pivot][c])) return std::nullopt;
    if (pivot != c)
      for (int j = 0; j < 8; ++j) std::swap(a[c][j], a[pivot][j]);
    double inv = 1.0 / a[c][c];
    for (int j = 0; j < 8; ++j) a[c][j] *= inv;
    for (int r = 0; r < 4; ++r) {
      if (r == c) continue;
      double f = a[r][c];
      if (f != 0.0)
        for (int j = 0; j < 8; ++j) a[r][j] -= f * a[c][j];
    }
  }
  Matrix4 r;
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j) r.m[i][j] = static_cast<float>(a[i][j + 4]);
  if (!r.is_finite()) return std::nullopt;
  return r;
}

Matrix3 Matrix4::linear() const {
  Matrix3 r;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) r.m[i][j] = m[i][j];
  return r;
}

bool Matrix4::is_identity() const {
  return *this == identity();
}

bool Matrix4::is_finite() const {
  for (const auto& row : m)
    for (float v : row)
      if (!std::isfinite(v)) return false;
  return true;
}

std::string Matrix4::to_string() const {
  std::ostringstream os;
  os << '[';
  for (int i = 0; i < 4; ++i)
    os << (i ? ", " : "") << '[' << m[i][0] << ", " << m[i][1] << ", " << m[i][2] << ", " << m[i][3]
       << ']';
  os << ']';
  return os.str();
}

}  // namespace nrlab
