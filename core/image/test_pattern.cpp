#include "core/image/test_pattern.h"

#include <cmath>
#include <cstdint>
#include <numbers>

#include "core/base/error.h"
#include "core/base/format.h"
#include "core/base/strings.h"

namespace nrlab {

namespace {

constexpr double kTau = 2 * std::numbers::pi;

/// A hash of integer lattice coordinates to [0, 1) (for value noise).
double lattice(int64_t x, int64_t y, uint32_t seed) {
  auto h = static_cast<uint64_t>(x) * 0x9E3779B97F4A7C15ull ^ static_cast<uint64_t>(y) * 0xC2B2AE3D27D4EB4Full ^
           (static_cast<uint64_t>(seed) << 32);
  h ^= h >> 31;
  h *= 0xBF58476D1CE4E5B9ull;
  h ^= h >> 29;
  return static_cast<double>(h >> 11) * 0x1.0p-53;
}

/// Bilinearly interpolated value noise with a smooth fade.
double value_noise(double x, double y, uint32_t seed) {
  const double fx = std::floor(x), fy = std::floor(y);
  const auto ix = static_cast<int64_t>(fx), iy = static_cast<int64_t>(fy);
  auto fade = [](double t) { return t * t * (3 - 2 * t); };
  const double tx = fade(x - fx), ty = fade(y - fy);
  const double a = lattice(ix, iy, seed), b = lattice(ix + 1, iy, seed);
  const double c = lattice(ix, iy + 1, seed), d = lattice(ix + 1, iy + 1, seed);
  return (a + (b - a) * tx) * (1 - ty) + (c + (d - c) * tx) * ty;
}

/// Fractal noise in [0, 1]: `octaves` octaves starting at 4 cells across the unit square.
double fbm(double u, double v, int octaves, uint32_t seed) {
  double sum = 0, norm = 0, amp = 1, freq = 4;
  for (int o = 0; o < octaves; ++o) {
    sum += amp * value_noise(u * freq, v * freq, seed + static_cast<uint32_t>(o) * 7919u);
    norm += amp;
    amp *= 0.62;
    freq *= 2;
  }
  return sum / norm;
}

Rgb detail_pixel(double u, double v, int width) {
  // Four quadrants with different kinds of detail.
  if (u < 0.5 && v < 0.5) {  // colour fractal
    const int oct = 12;
    return {static_cast<float>(fbm(u, v, oct, 1)), static_cast<float>(fbm(u, v, oct, 2)),
            static_cast<float>(fbm(u, v, oct, 3))};
  }
  if (u >= 0.5 && v < 0.5) {  // zone plate, frequency rising to Nyquist at the quadrant edge
    const double x = (u - 0.75) * 2, y = (v - 0.25) * 2;  // [-0.5, 0.5]
    const double r2 = x * x + y * y;
    const double w = 0.5 * width;  // quadrant width in pixels
    // Beyond r = 0.5 the frequency would pass Nyquist and the pattern would alias: flat there.
    const auto g = r2 > 0.25 ? 0.5f : static_cast<float>(0.5 + 0.5 * std::cos(kTau * r2 * w));
    return {g, 0.8f * g + 0.1f, 1.f - g};
  }
  if (u < 0.5 && v >= 0.5) {  // Siemens star with 64 spokes over a soft colour gradient
    const double x = u - 0.25, y = v - 0.75;
    const double a = std::atan2(y, x);
    const float s = std::sin(64 * a) > 0 ? 1.f : 0.f;
    return {s * 0.9f + 0.05f, s * static_cast<float>(u * 2), static_cast<float>(1 - s) * 0.7f};
  }
  // one-pixel grid lines every 8 pixels over fractal noise
  const double px = u * width, py = v * width;
  const bool line = std::fmod(std::floor(px), 8.0) == 0 || std::fmod(std::floor(py), 8.0) == 0;
  const auto n = static_cast<float>(fbm(u, v, 8, 4));
  return line ? Rgb{1.f, 1.f, 0.2f} : Rgb{0.2f * n, 0.5f * n, n};
}

}  // namespace

const std::vector<std::string>& test_pattern_names() {
  static const std::vector<std::string> names = {"checker", "detail", "zoneplate"};
  return names;
}

Image make_test_pattern(const std::string& name, int width, int height) {
  const auto& names = test_pattern_names();
  if (std::find(names.begin(), names.end(), name) == names.end())
    throw InputError("builtin:" + name, format("unknown test pattern{}; known: {}",
                                               did_you_mean(name, names), join(names, ", ")));
  if (width < 1 || height < 1 || width > 65536 || height > 65536)
    throw InputError("builtin:" + name, format("invalid size {}x{}", width, height));
  Image img(width, height, 3);
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x) {
      const double u = (x + 0.5) / width, v = (y + 0.5) / height;
      Rgb c;
      if (name == "detail") {
        c = detail_pixel(u, v, width);
      } else if (name == "zoneplate") {
        const double cx = u - 0.5, cy = v - 0.5, r2 = cx * cx + cy * cy;
        const auto g = r2 > 0.25 ? 0.5f : static_cast<float>(0.5 + 0.5 * std::cos(kTau * r2 * width));
        c = Rgb{g, g, g};
      } else {
        const bool odd = (static_cast<int>(u * 8) + static_cast<int>(v * 8)) % 2 == 1;
        c = odd ? Rgb{0.9f, 0.2f, 0.1f} : Rgb{0.1f, 0.3f, 0.8f};
      }
      img.set_rgb(x, y, c);
    }
  return img;
}

}  // namespace nrlab
