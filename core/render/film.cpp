#include "core/render/film.h"

#include <cmath>

#include "core/base/check.h"

namespace nrlab {

Film::Film(Vec2i resolution, bool radiance) : m_resolution(resolution), m_radiance(radiance) {
  NR_CHECK(resolution.x, >, 0);
  NR_CHECK(resolution.y, >, 0);
  size_t n = static_cast<size_t>(resolution.x) * static_cast<size_t>(resolution.y);
  m_sum.assign(n, Vec3d(0.0));
  m_sum_sq.assign(n, Vec3d(0.0));
  m_alpha.assign(n, 0.0);
  m_count.assign(n, 0);
}

bool Film::add_sample(int x, int y, const Rgb& v, float alpha, FilmStats& stats) {
  ++stats.samples;
  // One bad component drops the whole sample: a partial sample would bias the colour.
  if (std::isnan(v.x) || std::isnan(v.y) || std::isnan(v.z) || std::isnan(alpha)) {
    ++stats.dropped_nan;
    return false;
  }
  if (std::isinf(v.x) || std::isinf(v.y) || std::isinf(v.z) || std::isinf(alpha)) {
    ++stats.dropped_inf;
    return false;
  }
  if (m_radiance && (v.x < 0 || v.y < 0 || v.z < 0)) {
    ++stats.dropped_negative;
    return false;
  }
  size_t i = index(x, y);
  Vec3d d(v);
  m_sum[i] += d;
  m_sum_sq[i] += d * d;
  m_alpha[i] += alpha;
  ++m_count[i];
  return true;
}

void Film::merge_stats(const FilmStats& s) {
  m_stats.samples += s.samples;
  m_stats.dropped_nan += s.dropped_nan;
  m_stats.dropped_inf += s.dropped_inf;
  m_stats.dropped_negative += s.dropped_negative;
}

Image Film::mean() const {
  Image img(m_resolution.x, m_resolution.y, 4);
  for (int y = 0; y < m_resolution.y; ++y)
    for (int x = 0; x < m_resolution.x; ++x) {
      size_t i = index(x, y);
      if (m_count[i] == 0) continue;
      double inv = 1.0 / m_count[i];
      for (int c = 0; c < 3; ++c) img.at(x, y, c) = static_cast<float>(m_sum[i][c] * inv);
      img.at(x, y, 3) = static_cast<float>(m_alpha[i] * inv);
    }
  return img;
}

Image Film::variance_of_mean() const {
  Image img(m_resolution.x, m_resolution.y, 3);
  for (int y = 0; y < m_resolution.y; ++y)
    for (int x = 0; x < m_resolution.x; ++x) {
      size_t i = index(x, y);
      double n = m_count[i];
      if (n < 2) continue;
      for (int c = 0; c < 3; ++c) {
        double mean = m_sum[i][c] / n;
        // Unbiased sample variance; max() guards against round-off making it negative.
        double var = std::max(0.0, (m_sum_sq[i][c] - n * mean * mean) / (n - 1));
        img.at(x, y, c) = static_cast<float>(var / n);
      }
    }
  return img;
}

}  // namespace nrlab
