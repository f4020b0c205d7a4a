// Pixel reconstruction filters by importance sampling (filter importance sampling, Ernst et al.
// 2006): each camera sample is jittered around the pixel centre with the filter's distribution
// and weighted 1, which is exact for non-negative filters and keeps pixels independent, so
// images do not depend on tile boundaries or thread count.
#pragma once

#include <string>

#include "core/math/vector.h"

namespace nrlab {

class Config;

class PixelFilter {
 public:
  enum class Type { Box, Tent, Gaussian };

  /// `radius`: support half-width in pixels; `sigma`: the Gaussian's standard deviation in
  /// pixels (ignored by the others).
  explicit PixelFilter(Type type = Type::Box, float radius = 0.5f, float sigma = 0.5f);

  Type type() const { return m_type; }
  float radius() const { return m_radius; }
  float sigma() const { return m_sigma; }

  /// Offset from the pixel centre for a uniform sample u in [0,1)^2, distributed as the filter.
  Vec2f sample(const Vec2f& u) const;
  /// The normalized filter value at an offset (for tests).
  float pdf(const Vec2f& offset) const;

  /// Reads `filter` (box | tent | gaussian), `filter_radius` and `filter_sigma`.
  static PixelFilter from_config(const Config& film);
  std::string to_string() const;

 private:
  Type m_type;
  float m_radius, m_sigma;
  /// Gaussian: erf(radius / (sigma sqrt 2)), the truncated CDF's bound in erf space, computed
  /// once rather than per camera sample.
  float m_erf_bound = 1.f;
};

}  // namespace nrlab
