#include "core/image/color.h"

#include <array>

namespace nrlab {

float srgb8_to_linear(uint8_t v) {
  static const std::array<float, 256> table = [] {
    std::array<float, 256> t{};
    for (int i = 0; i < 256; ++i)
      t[static_cast<size_t>(i)] = srgb_to_linear(static_cast<float>(i) / 255.f);
    return t;
  }();
  return table[v];
}

uint8_t linear_to_srgb8(float v) {
  if (!(v > 0.f)) return 0;  // also maps NaN to 0
  float e = linear_to_srgb(v) * 255.f + 0.5f;
  return static_cast<uint8_t>(std::min(255.f, e));
}

}  // namespace nrlab
