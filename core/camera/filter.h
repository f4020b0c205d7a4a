// Pixel reconstruction filters by importance sampling (filter importance sampling, Ernst et al.
// 2006): each camera sample is jittered around the pixel centre with the filter's distribution
// and weighted 1, which is exact for non-negative filters and keeps pixels independent, so
// images do not depend on tile boundaries or thread count.
#pragma once

#include <string>

#include "core/math/vector.h"

namespace nrlab {

class Config;

struct PixelFilter {
  enum class Type { Box, Tent, Gaussian };
  Type type = Type::Box;
  float radius = 0.5f;  ///< support half-width in pixels
  float sigma = 0.5f;   ///< Gaussian standard deviation in pixels

  /// Offset from the pixel centre for a uniform sample u in [0,1)^2, distributed as the filter.
  Vec2f sample(const Vec2f& u) const;
  /// The normalized filter value at an offset (for tests).
  float pdf(const Vec2f& offset) const;

  /// Reads `filter` (box | tent | gaussian), `filter_radius` and `filter_sigma`.
  static PixelFilter from_config(const Config& film);
  std::string to_string() const;
};

}  // namespace nrlab
