#include "core/image/image.h"

#include <cmath>

#include "core/base/check.h"
#include "core/base/format.h"

namespace nrlab {

Image::Image(int width, int height, int channels, float fill)
    : m_width(width), m_height(height), m_channels(channels) {
  NR_CHECK(width, >=, 0);
  NR_CHECK(height, >=, 0);
  NR_CHECK_MSG(channels >= 1 && channels <= 4, "image channels must be 1 to 4, got {}", channels);
  m_data.assign(pixel_count() * static_cast<size_t>(channels), fill);
}

Rgb Image::rgb(int x, int y) const {
  const float* p = &m_data[index(x, y)];
  if (m_channels < 3) return Rgb(p[0]);
  return {p[0], p[1], p[2]};
}

void Image::set_rgb(int x, int y, const Rgb& v) {
  float* p = &m_data[index(x, y)];
  if (m_channels < 3) {
    p[0] = luminance(v);
    return;
  }
  p[0] = v.x;
  p[1] = v.y;
  p[2] = v.z;
}

bool Image::all_finite() const {
  for (float v : m_data)
    if (!std::isfinite(v)) return false;
  return true;
}

Image Image::with_channels(int channels) const {
  Image out(m_width, m_height, channels);
  for (int y = 0; y < m_height; ++y)
    for (int x = 0; x < m_width; ++x) {
      for (int c = 0; c < channels; ++c) {
        float v;
        if (c < m_channels)
          v = at(x, y, c);
        else if (c == 3)
          v = 1.f;  // new alpha channel is opaque
        else
          v = m_channels == 1 ? at(x, y, 0) : 0.f;  // grey broadcast
        out.at(x, y, c) = v;
      }
    }
  return out;
}

std::string Image::to_string() const {
  return format("Image({}x{}, {} channels)", m_width, m_height, m_channels);
}

}  // namespace nrlab
