// Scalar constants and helpers shared by all of nrlab's math.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>

namespace nrlab {

inline constexpr float kPi = 3.14159265358979323846f;
inline constexpr float kInvPi = 0.31830988618379067154f;
inline constexpr float kInv2Pi = 0.15915494309189533577f;
inline constexpr float kInv4Pi = 0.07957747154594766788f;
inline constexpr float kPiOver2 = 1.57079632679489661923f;
inline constexpr float kPiOver4 = 0.78539816339744830961f;
inline constexpr float kInfinity = std::numeric_limits<float>::infinity();
/// The largest float below 1: uniform samples live in [0, kOneMinusEpsilon].
inline constexpr float kOneMinusEpsilon = 0x1.fffffep-1f;

template <class T>
constexpr T sqr(T x) {
  return x * x;
}
template <class T>
constexpr T clamp(T v, T lo, T hi) {
  return v < lo ? lo : (v > hi ? hi : v);
}
template <class T, class F>
constexpr T lerp(F t, const T& a, const T& b) {
  return (1 - t) * a + t * b;
}
inline constexpr float radians(float deg) {
  return deg * (kPi / 180.f);
}
inline constexpr float degrees(float rad) {
  return rad * (180.f / kPi);
}
/// sqrt that treats tiny negative round-off as zero.
inline float safe_sqrt(float x) {
  return std::sqrt(std::max(0.f, x));
}
inline double safe_sqrt(double x) {
  return std::sqrt(std::max(0.0, x));
}
inline float safe_acos(float x) {
  return std::acos(clamp(x, -1.f, 1.f));
}
inline float safe_asin(float x) {
  return std::asin(clamp(x, -1.f, 1.f));
}

inline uint32_t float_to_bits(float f) {
  uint32_t u;
  std::memcpy(&u, &f, sizeof f);
  return u;
}
inline float bits_to_float(uint32_t u) {
  float f;
  std::memcpy(&f, &u, sizeof f);
  return f;
}
/// The next representable float towards +infinity / -infinity (pbrt-v4's NextFloatUp/Down).
inline float next_float_up(float v) {
  if (std::isinf(v) && v > 0.f) return v;
  if (v == -0.f) v = 0.f;
  uint32_t u = float_to_bits(v);
  u = v >= 0 ? u + 1 : u - 1;
  return bits_to_float(u);
}
inline float next_float_down(float v) {
  if (std::isinf(v) && v < 0.f) return v;
  if (v == 0.f) v = -0.f;
  uint32_t u = float_to_bits(v);
  u = v > 0 ? u - 1 : u + 1;
  return bits_to_float(u);
}

/// next_float_up(v) when dir > 0, next_float_down(v) when dir < 0, v otherwise (also for a
/// NaN dir), bit for bit, without branches: which way a ray leaves a surface is data the CPU
/// cannot predict (offset_ray_origin rounds three coordinates per spawned ray).
[[gnu::always_inline]] inline float next_float_toward(float v, float dir) {
  const uint32_t b = float_to_bits(v);
  const bool up = dir > 0, down = dir < 0;
  // One step of the magnitude up when the direction agrees with v's sign, else down.
  uint32_t r = up != ((b >> 31) != 0) ? b + 1 : b - 1;
  // Both zeros step to the smallest denormal of the direction's sign; an infinity at the end
  // of the direction stays.
  r = v == 0.f ? (up ? 0x00000001u : 0x80000001u) : r;
  r = std::isinf(v) && (v > 0) == up ? b : r;
  return bits_to_float(up || down ? r : b);
}

/// Error bound factor gamma(n) = n*eps / (1 - n*eps) for n floating-point operations
/// (Higham; pbrt-v4 section 6.8), with eps the unit roundoff 2^-24.
inline constexpr float gamma(int n) {
  constexpr float kMachineEpsilon = std::numeric_limits<float>::epsilon() * 0.5f;
  return (static_cast<float>(n) * kMachineEpsilon) / (1 - static_cast<float>(n) * kMachineEpsilon);
}

}  // namespace nrlab
