// A ray with its valid parameter interval [tmin, tmax].
#pragma once

#include "core/math/vector.h"

namespace nrlab {

struct Ray {
  Vec3f o;  ///< origin
  Vec3f d;  ///< direction (not necessarily normalized)
  float tmin = 0.f;
  float tmax = kInfinity;

  Vec3f at(float t) const { return o + d * t; }
  /// Origin and direction finite, direction non-zero and tmin <= tmax (NaN-safe).
  bool is_valid() const {
    return is_finite(o) && is_finite(d) && (d.x != 0 || d.y != 0 || d.z != 0) && tmin <= tmax &&
           !std::isnan(tmin) && !std::isnan(tmax);
  }
};

}  // namespace nrlab
