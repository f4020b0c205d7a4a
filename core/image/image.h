// A float image with 1 to 4 interleaved channels (linear values unless stated otherwise).
// The one image type of nrlab: films, textures, datasets and metrics all use it.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include "core/math/vector.h"

namespace nrlab {

class Image {
 public:
  Image() = default;
  /// A width x height image with `channels` (1 to 4) channels, every value `fill`.
  Image(int width, int height, int channels, float fill = 0.f);

  int width() const { return m_width; }
  int height() const { return m_height; }
  int channels() const { return m_channels; }
  size_t pixel_count() const {
    return static_cast<size_t>(m_width) * static_cast<size_t>(m_height);
  }
  bool empty() const { return m_data.empty(); }

  float* data() { return m_data.data(); }
  const float* data() const { return m_data.data(); }
  std::vector<float>& values() { return m_data; }
  const std::vector<float>& values() const { return m_data; }

  float& at(int x, int y, int c) { return m_data[index(x, y) + static_cast<size_t>(c)]; }
  float at(int x, int y, int c) const { return m_data[index(x, y) + static_cast<size_t>(c)]; }
  /// The first three channels (a 1-channel image is broadcast to grey).
  Rgb rgb(int x, int y) const;
  void set_rgb(int x, int y, const Rgb& v);
  /// The fourth channel, or 1 when the image has no alpha.
  float alpha(int x, int y) const { return m_channels == 4 ? at(x, y, 3) : 1.f; }

  /// True when no value is NaN or infinite.
  bool all_finite() const;
  /// A copy with `channels` channels: drops channels, broadcasts grey, or adds alpha = 1.
  Image with_channels(int channels) const;

  std::string to_string() const;

 private:
  size_t index(int x, int y) const {
    return (static_cast<size_t>(y) * static_cast<size_t>(m_width) + static_cast<size_t>(x)) *
           static_cast<size_t>(m_channels);
  }

  int m_width = 0, m_height = 0, m_channels = 0;
  std::vector<float> m_data;
};

}  // namespace nrlab
