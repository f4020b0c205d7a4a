// Small fixed-size vectors. Own types rather than Eigen: they compile in a fraction of the time
// (they are in every header), keep float semantics explicit for error-bounded ray spawning,
// and read like pbrt. Eigen remains available for dense linear algebra where it is needed.
//
// Points, directions and normals share one type; transforms have explicit point(), vector()
// and normal() functions, so the distinction lives where it matters.
#pragma once

#include <ostream>
#include <sstream>
#include <string>

#include "core/math/common.h"

namespace nrlab {

template <class T>
struct Vector2 {
  using value_type = T;
  static constexpr int kSize = 2;
  T x{}, y{};

  constexpr Vector2() = default;
  constexpr Vector2(T x_, T y_) : x(x_), y(y_) {}
  constexpr explicit Vector2(T v) : x(v), y(v) {}
  template <class U>
  constexpr explicit Vector2(const Vector2<U>& v)
      : x(static_cast<T>(v.x)), y(static_cast<T>(v.y)) {}

  constexpr T& operator[](int i) { return i == 0 ? x : y; }
  constexpr T operator[](int i) const { return i == 0 ? x : y; }
  constexpr Vector2 operator+(const Vector2& o) const { return {x + o.x, y + o.y}; }
  constexpr Vector2 operator-(const Vector2& o) const { return {x - o.x, y - o.y}; }
  constexpr Vector2 operator*(const Vector2& o) const { return {x * o.x, y * o.y}; }
  constexpr Vector2 operator/(const Vector2& o) const { return {x / o.x, y / o.y}; }
  constexpr Vector2 operator*(T s) const { return {x * s, y * s}; }
  constexpr Vector2 operator/(T s) const { return {x / s, y / s}; }
  constexpr Vector2 operator-() const { return {-x, -y}; }
  constexpr Vector2& operator+=(const Vector2& o) { return *this = *this + o; }
  constexpr Vector2& operator-=(const Vector2& o) { return *this = *this - o; }
  constexpr Vector2& operator*=(T s) { return *this = *this * s; }
  constexpr bool operator==(const Vector2& o) const { return x == o.x && y == o.y; }
  constexpr bool operator!=(const Vector2& o) const { return !(*this == o); }
  std::string to_string() const;
};

template <class T>
struct Vector3 {
  using value_type = T;
  static constexpr int kSize = 3;
  T x{}, y{}, z{};

  constexpr Vector3() = default;
  constexpr Vector3(T x_, T y_, T z_) : x(x_), y(y_), z(z_) {}
  constexpr explicit Vector3(T v) : x(v), y(v), z(v) {}
  template <class U>
  constexpr explicit Vector3(const Vector3<U>& v)
      : x(static_cast<T>(v.x)), y(static_cast<T>(v.y)), z(static_cast<T>(v.z)) {}

  constexpr T& operator[](int i) { return i == 0 ? x : (i == 1 ? y : z); }
  constexpr T operator[](int i) const { return i == 0 ? x : (i == 1 ? y : z); }
  constexpr Vector3 operator+(const Vector3& o) const { return {x + o.x, y + o.y, z + o.z}; }
  constexpr Vector3 operator-(const Vector3& o) const { return {x - o.x, y - o.y, z - o.z}; }
  constexpr Vector3 operator*(const Vector3& o) const { return {x * o.x, y * o.y, z * o.z}; }
  constexpr Vector3 operator/(const Vector3& o) const { return {x / o.x, y / o.y, z / o.z}; }
  constexpr Vector3 operator*(T s) const { return {x * s, y * s, z * s}; }
  constexpr Vector3 operator/(T s) const { return {x / s, y / s, z / s}; }
  constexpr Vector3 operator-() const { return {-x, -y, -z}; }
  constexpr Vector3& operator+=(const Vector3& o) { return *this = *this + o; }
  constexpr Vector3& operator-=(const Vector3& o) { return *this = *this - o; }
  constexpr Vector3& operator*=(const Vector3& o) { return *this = *this * o; }
  constexpr Vector3& operator*=(T s) { return *this = *this * s; }
  constexpr Vector3& operator/=(T s) { return *this = *this / s; }
  constexpr bool operator==(const Vector3& o) const { return x == o.x && y == o.y && z == o.z; }
  constexpr bool operator!=(const Vector3& o) const { return !(*this == o); }
  std::string to_string() const;
};

template <class T>
struct Vector4 {
  using value_type = T;
  static constexpr int kSize = 4;
  T x{}, y{}, z{}, w{};

  constexpr Vector4() = default;
  constexpr Vector4(T x_, T y_, T z_, T w_) : x(x_), y(y_), z(z_), w(w_) {}
  constexpr Vector4(const Vector3<T>& v, T w_) : x(v.x), y(v.y), z(v.z), w(w_) {}
  constexpr explicit Vector4(T v) : x(v), y(v), z(v), w(v) {}

  constexpr T& operator[](int i) { return i == 0 ? x : (i == 1 ? y : (i == 2 ? z : w)); }
  constexpr T operator[](int i) const { return i == 0 ? x : (i == 1 ? y : (i == 2 ? z : w)); }
  constexpr Vector4 operator+(const Vector4& o) const {
    return {x + o.x, y + o.y, z + o.z, w + o.w};
  }
  constexpr Vector4 operator-(const Vector4& o) const {
    return {x - o.x, y - o.y, z - o.z, w - o.w};
  }
  constexpr Vector4 operator*(T s) const { return {x * s, y * s, z * s, w * s}; }
  constexpr bool operator==(const Vector4& o) const {
    return x == o.x && y == o.y && z == o.z && w == o.w;
  }
  constexpr Vector3<T> xyz() const { return {x, y, z}; }
  std::string to_string() const;
};

using Vec2f = Vector2<float>;
using Vec2d = Vector2<double>;
using Vec2i = Vector2<int>;
using Vec3f = Vector3<float>;
using Vec3d = Vector3<double>;
using Vec3i = Vector3<int>;
using Vec3u = Vector3<uint32_t>;
using Vec4f = Vector4<float>;
/// Linear RGB radiance, reflectance or weight.
using Rgb = Vector3<float>;

template <class T>
constexpr Vector2<T> operator*(T s, const Vector2<T>& v) {
  return v * s;
}
template <class T>
constexpr Vector3<T> operator*(T s, const Vector3<T>& v) {
  return v * s;
}
template <class T>
constexpr Vector4<T> operator*(T s, const Vector4<T>& v) {
  return v * s;
}

template <class T>
constexpr T dot(const Vector2<T>& a, const Vector2<T>& b) {
  return a.x * b.x + a.y * b.y;
}
template <class T>
constexpr T dot(const Vector3<T>& a, const Vector3<T>& b) {
  return a.x * b.x + a.y * b.y + a.z * b.z;
}
template <class T>
constexpr T abs_dot(const Vector3<T>& a, const Vector3<T>& b) {
  return std::abs(dot(a, b));
}
/// Cross product with a fused multiply-subtract (difference of products), as in pbrt-v4, so
/// nearly parallel vectors keep their precision.
template <class T>
inline Vector3<T> cross(const Vector3<T>& a, const Vector3<T>& b) {
  auto dop = [](T p, T q, T r, T s) {
    T rs = r * s;
    T err = std::fma(-r, s, rs);
    return std::fma(p, q, -rs) + err;
  };
  return {dop(a.y, b.z, a.z, b.y), dop(a.z, b.x, a.x, b.z), dop(a.x, b.y, a.y, b.x)};
}
template <class T>
inline T length(const Vector3<T>& v) {
  return std::sqrt(dot(v, v));
}
template <class T>
constexpr T length_squared(const Vector3<T>& v) {
  return dot(v, v);
}
template <class T>
inline T length(const Vector2<T>& v) {
  return std::sqrt(dot(v, v));
}
template <class T>
inline Vector3<T> normalize(const Vector3<T>& v) {
  return v / length(v);
}
template <class T>
inline T distance(const Vector3<T>& a, const Vector3<T>& b) {
  return length(a - b);
}
template <class T>
constexpr Vector3<T> min(const Vector3<T>& a, const Vector3<T>& b) {
  return {std::min(a.x, b.x), std::min(a.y, b.y), std::min(a.z, b.z)};
}
template <class T>
constexpr Vector3<T> max(const Vector3<T>& a, const Vector3<T>& b) {
  return {std::max(a.x, b.x), std::max(a.y, b.y), std::max(a.z, b.z)};
}
template <class T>
inline Vector3<T> abs(const Vector3<T>& v) {
  return {std::abs(v.x), std::abs(v.y), std::abs(v.z)};
}
template <class T>
constexpr T min_component(const Vector3<T>& v) {
  return std::min({v.x, v.y, v.z});
}
template <class T>
constexpr T max_component(const Vector3<T>& v) {
  return std::max({v.x, v.y, v.z});
}
template <class T>
constexpr int max_dimension(const Vector3<T>& v) {
  return v.x > v.y ? (v.x > v.z ? 0 : 2) : (v.y > v.z ? 1 : 2);
}
template <class T>
inline bool is_finite(const Vector3<T>& v) {
  // x * 0 is +-0 for finite x and NaN for an infinity or NaN: one comparison, no branches
  // (the renderer's guards test several vectors per light sample and per ray).
  return v.x * T(0) + v.y * T(0) + v.z * T(0) == T(0);
}
template <class T>
inline bool is_finite(const Vector2<T>& v) {
  return std::isfinite(v.x) && std::isfinite(v.y);
}
/// v / |v| with one square root and one division where v's squared length is safely inside
/// the normal float range (any direction or normal of a sane scene); otherwise v is first
/// scaled by its largest component so that tiny and huge vectors keep their direction.
/// `fallback` for a zero or non-finite v.
inline Vector3<float> unit_vector(const Vector3<float>& v, const Vector3<float>& fallback) {
  const float len2 = dot(v, v);
  if (len2 > 1e-30f && len2 < 1e30f) return v * (1.f / std::sqrt(len2));
  const float m = max_component(abs(v));
  if (!(m > 0) || !std::isfinite(m) || !is_finite(v)) return fallback;
  const Vector3<float> s = v / m;
  return s * (1.f / std::sqrt(dot(s, s)));
}
/// `v` flipped to lie in the hemisphere of `ref`.
template <class T>
constexpr Vector3<T> face_forward(const Vector3<T>& v, const Vector3<T>& ref) {
  return dot(v, ref) < 0 ? -v : v;
}
/// Luminance of linear Rec.709 / sRGB primaries.
constexpr float luminance(const Rgb& c) {
  return 0.2126f * c.x + 0.7152f * c.y + 0.0722f * c.z;
}

template <class T>
std::ostream& operator<<(std::ostream& os, const Vector2<T>& v) {
  return os << '[' << v.x << ", " << v.y << ']';
}
template <class T>
std::ostream& operator<<(std::ostream& os, const Vector3<T>& v) {
  return os << '[' << v.x << ", " << v.y << ", " << v.z << ']';
}
template <class T>
std::ostream& operator<<(std::ostream& os, const Vector4<T>& v) {
  return os << '[' << v.x << ", " << v.y << ", " << v.z << ", " << v.w << ']';
}

template <class T>
std::string Vector2<T>::to_string() const {
  std::ostringstream os;
  os << *this;
  return os.str();
}
template <class T>
std::string Vector3<T>::to_string() const {
  std::ostringstream os;
  os << *this;
  return os.str();
}
template <class T>
std::string Vector4<T>::to_string() const {
  std::ostringstream os;
  os << *this;
  return os.str();
}

}  // namespace nrlab
