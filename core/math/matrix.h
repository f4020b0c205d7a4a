// 3x3 and 4x4 matrices, row-major: m[row][col]; vectors are columns (y = M x).
#pragma once

#include <array>
#include <optional>
#include <string>

#include "core/math/vector.h"

namespace nrlab {

struct Matrix3 {
  std::array<std::array<float, 3>, 3> m{};

  static Matrix3 identity();
  /// Columns c0, c1, c2.
  static Matrix3 from_columns(const Vec3f& c0, const Vec3f& c1, const Vec3f& c2);
  Vec3f operator*(const Vec3f& v) const;
  Matrix3 operator*(const Matrix3& o) const;
  Matrix3 transpose() const;
  float determinant() const;
  std::optional<Matrix3> inverse() const;
  Vec3f column(int c) const { return {m[0][c], m[1][c], m[2][c]}; }
  bool operator==(const Matrix3& o) const { return m == o.m; }
  std::string to_string() const;
};

struct Matrix4 {
  std::array<std::array<float, 4>, 4> m{};

  static Matrix4 identity();
  /// From 16 values in row-major order.
  static Matrix4 from_rows(const std::array<float, 16>& v);
  /// From 16 values in column-major order (glTF, OpenGL).
  static Matrix4 from_columns(const std::array<float, 16>& v);
  /// Rotation/scale block `r` and translation `t`.
  static Matrix4 from_linear(const Matrix3& r, const Vec3f& t);

  Matrix4 operator*(const Matrix4& o) const;
  Vec4f operator*(const Vec4f& v) const;
  Matrix4 transpose() const;
  /// Inverse computed in double precision; nullopt when singular.
  std::optional<Matrix4> inverse() const;
  Matrix3 linear() const;
  Vec3f translation() const { return {m[0][3], m[1][3], m[2][3]}; }
  bool is_identity() const;
  bool is_finite() const;
  bool operator==(const Matrix4& o) const { return m == o.m; }
  std::string to_string() const;
};

}  // namespace nrlab
