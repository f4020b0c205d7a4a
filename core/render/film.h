// The film: per-pixel accumulation of sample values with a variance estimate, and the guard
// that keeps NaN, infinite and (for radiance) negative samples out of every image. Dropped
// samples are counted per kind and reported in summary.json; no NaN pixel is ever written.
//
// Each pixel keeps sums in double precision of the value, its square and the coverage alpha,
// and its sample count. A pixel is only ever touched by the thread that renders its tile, and
// its samples are added in sample-index order, so the result is bit-identical for any thread
// count.
#pragma once

#include <cstdint>
#include <vector>

#include "core/image/image.h"

namespace nrlab {

struct FilmStats {
  int64_t samples = 0;           ///< samples added (accepted + dropped)
  int64_t dropped_nan = 0;       ///< a NaN component
  int64_t dropped_inf = 0;       ///< an infinite component
  int64_t dropped_negative = 0;  ///< a negative component (radiance films only)
};

class Film {
 public:
  /// `radiance`: values are radiance-like and must be non-negative (AOV films of normals or
  /// positions accept negative values).
  Film(Vec2i resolution, bool radiance);

  Vec2i resolution() const { return m_resolution; }

  /// Adds one sample to pixel (x, y). Returns false (and counts it) when it was dropped.
  /// `stats` is the caller's per-thread tally (merged with merge_stats()).
  bool add_sample(int x, int y, const Rgb& value, float alpha, FilmStats& stats);
  void merge_stats(const FilmStats& s);
  const FilmStats& stats() const { return m_stats; }

  /// Mean value per pixel (RGB) and mean coverage (A): a 4-channel image. Pixels without an
  /// accepted sample are 0.
  Image mean() const;
  /// Per-pixel variance of the mean (sample variance / n) per RGB channel; 0 where n < 2.
  Image variance_of_mean() const;
  /// Accepted samples per pixel.
  uint32_t sample_count(int x, int y) const { return m_count[index(x, y)]; }

 private:
  size_t index(int x, int y) const {
    return static_cast<size_t>(y) * static_cast<size_t>(m_resolution.x) + static_cast<size_t>(x);
  }

  Vec2i m_resolution;
  bool m_radiance;
  std::vector<Vec3d> m_sum, m_sum_sq;
  std::vector<double> m_alpha;
  std::vector<uint32_t> m_count;
  FilmStats m_stats;
};

}  // namespace nrlab
