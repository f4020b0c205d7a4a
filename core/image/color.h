// sRGB transfer functions (IEC 61966-2-1): the piecewise curve, not a 2.2 gamma.
#pragma once

#include <cmath>
#include <cstdint>

#include "core/math/vector.h"

namespace nrlab {

/// Encoded sRGB value in [0, 1] to linear.
inline float srgb_to_linear(float v) {
  return v <= 0.04045f ? v / 12.92f : std::pow((v + 0.055f) / 1.055f, 2.4f);
}
/// Linear value to encoded sRGB; input clamped to [0, 1].
inline float linear_to_srgb(float v) {
  v = clamp(v, 0.f, 1.f);
  // pow() rounding would map 1 to 1 - 2^-24; white must stay exactly white.
  if (v >= 1.f) return 1.f;
  return v <= 0.0031308f ? 12.92f * v : 1.055f * std::pow(v, 1.f / 2.4f) - 0.055f;
}
inline Rgb srgb_to_linear(const Rgb& c) {
  return {srgb_to_linear(c.x), srgb_to_linear(c.y), srgb_to_linear(c.z)};
}
inline Rgb linear_to_srgb(const Rgb& c) {
  return {linear_to_srgb(c.x), linear_to_srgb(c.y), linear_to_srgb(c.z)};
}

/// Decodes an 8-bit sRGB value to linear through a 256-entry table.
float srgb8_to_linear(uint8_t v);
/// Encodes a linear value to 8-bit sRGB with rounding to nearest.
uint8_t linear_to_srgb8(float v);

}  // namespace nrlab
