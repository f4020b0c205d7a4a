#include "core/scene/procedural_texture.h"

#include <cmath>

#include "core/base/error.h"
#include "core/base/parallel.h"

namespace nrlab {

namespace {

uint32_t hash3(int x, int y, uint64_t seed) {
  uint64_t h = static_cast<uint64_t>(static_cast<uint32_t>(x)) * 0x9E3779B97F4A7C15ull ^
               (static_cast<uint64_t>(static_cast<uint32_t>(y)) * 0xC2B2AE3D27D4EB4Full) ^
               (seed * 0x165667B19E3779F9ull);
  h ^= h >> 33;
  h *= 0xff51afd7ed558ccdull;
  h ^= h >> 33;
  return static_cast<uint32_t>(h);
}

// Smoothly interpolated lattice value noise in [0, 1], periodic with `period` cells so that
// the texture tiles seamlessly across the UV seam.
float value_noise(float x, float y, int period, uint64_t seed) {
  int xi = static_cast<int>(std::floor(x)), yi = static_cast<int>(std::floor(y));
  float fx = x - static_cast<float>(xi), fy = y - static_cast<float>(yi);
  auto wrap = [period](int v) { return ((v % period) + period) % period; };
  auto lattice = [&](int i, int j) {
    return static_cast<float>(hash3(wrap(i), wrap(j), seed) >> 8) / 16777216.f;
  };
  float sx = fx * fx * (3 - 2 * fx), sy = fy * fy * (3 - 2 * fy);
  float a = lattice(xi, yi), b = lattice(xi + 1, yi), c = lattice(xi, yi + 1),
        d = lattice(xi + 1, yi + 1);
  return (a + (b - a) * sx) * (1 - sy) + (c + (d - c) * sx) * sy;
}

}  // namespace

ProceduralTexture::Kind ProceduralTexture::parse_kind(const std::string& name) {
  if (name == "checker") return Kind::Checker;
  if (name == "stripes") return Kind::Stripes;
  if (name == "grid") return Kind::Grid;
  if (name == "noise") return Kind::Noise;
  if (name == "gradient") return Kind::Gradient;
  throw InputError(SourceLocation{}, "unknown procedural texture '" + name + "'");
}

std::string ProceduralTexture::kind_name() const {
  switch (kind) {
    case Kind::Checker:
      return "checker";
    case Kind::Stripes:
      return "stripes";
    case Kind::Grid:
      return "grid";
    case Kind::Noise:
      return "noise";
    case Kind::Gradient:
      return "gradient";
  }
  return "?";
}

Image ProceduralTexture::rasterize() const {
  if (resolution.x <= 0 || resolution.y <= 0 || resolution.x > 16384 || resolution.y > 16384)
    throw InputError(SourceLocation{}, "procedural texture resolution must be in [1, 16384]");
  Image img(resolution.x, resolution.y, 3);
  const float ca = std::cos(radians(angle_deg)), sa = std::sin(radians(angle_deg));
  const int period = std::max(1, static_cast<int>(std::lround(frequency)));
  auto eval = [&](float u, float v) -> float {  // weight of color_b at (u, v)
    switch (kind) {
      case Kind::Checker: {
        int i = static_cast<int>(std::floor(u * frequency)),
            j = static_cast<int>(std::floor(v * frequency));
        return ((i + j) & 1) ? 1.f : 0.f;
      }
      case Kind::Stripes: {
        float t = (u * ca + v * sa) * frequency;
        return (t - std::floor(t)) < 0.5f ? 1.f : 0.f;
      }
      case Kind::Grid: {
        float fu = u * frequency - std::floor(u * frequency),
              fv = v * frequency - std::floor(v * frequency);
        return (fu < line_width || fv < line_width) ? 1.f : 0.f;
      }
      case Kind::Noise: {
        float sum = 0, amp = 1, norm = 0;
        for (int o = 0; o < octaves; ++o) {
          int p = period << o;
          sum += amp * value_noise(u * static_cast<float>(p), v * static_cast<float>(p), p,
                                   seed + static_cast<uint64_t>(o));
          norm += amp;
          amp *= 0.5f;
        }
        return sum / norm;
      }
      case Kind::Gradient:
        return u;
    }
    return 0.f;
  };
  constexpr int kSuper = 4;
  parallel_for(resolution.y, 8, [&](int64_t y0, int64_t y1, int) {
    for (int64_t y = y0; y < y1; ++y)
      for (int x = 0; x < resolution.x; ++x) {
        float w = 0;
        for (int sy = 0; sy < kSuper; ++sy)
          for (int sx = 0; sx < kSuper; ++sx) {
            float u = (static_cast<float>(x) + (static_cast<float>(sx) + 0.5f) / kSuper) /
                      static_cast<float>(resolution.x);
            // Row 0 is v = 0 (the top of the image), as in glTF.
            float v = (static_cast<float>(y) + (static_cast<float>(sy) + 0.5f) / kSuper) /
                      static_cast<float>(resolution.y);
            w += eval(u, v);
          }
        w /= kSuper * kSuper;
        img.set_rgb(x, static_cast<int>(y), color_a * (1 - w) + color_b * w);
      }
  });
  return img;
}

}  // namespace nrlab
