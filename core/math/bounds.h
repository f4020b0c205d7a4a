// Axis-aligned bounding boxes.
#pragma once

#include <string>

#include "core/math/vector.h"

namespace nrlab {

struct Bounds3f {
  /// Empty box: min = +inf, max = -inf, so that expand() of the first point gives that point.
  Vec3f min{kInfinity}, max{-kInfinity};

  Bounds3f() = default;
  Bounds3f(const Vec3f& a, const Vec3f& b) : min(nrlab::min(a, b)), max(nrlab::max(a, b)) {}

  bool empty() const { return min.x > max.x || min.y > max.y || min.z > max.z; }
  void expand(const Vec3f& p) {
    min = nrlab::min(min, p);
    max = nrlab::max(max, p);
  }
  void expand(const Bounds3f& b) {
    min = nrlab::min(min, b.min);
    max = nrlab::max(max, b.max);
  }
  Vec3f diagonal() const { return empty() ? Vec3f(0.f) : max - min; }
  Vec3f center() const { return (min + max) * 0.5f; }
  bool contains(const Vec3f& p) const {
    return p.x >= min.x && p.x <= max.x && p.y >= min.y && p.y <= max.y && p.z >= min.z &&
           p.z <= max.z;
  }
  /// Radius of the sphere around center() that encloses the box.
  float bounding_radius() const { return empty() ? 0.f : 0.5f * length(diagonal()); }
  /// Largest absolute coordinate of any corner (the scale that limits float precision).
  float max_abs_coordinate() const {
    return empty() ? 0.f : std::max(max_component(abs(min)), max_component(abs(max)));
  }
  /// Slab test; on a hit sets [t0, t1] to the overlap of the ray's span with the box.
  /// Conservative (pbrt-v4's 1 + 2 gamma(3) widening), so rays grazing a face still hit.
  bool intersect(const Vec3f& o, const Vec3f& d, float tmin, float tmax, float* t0,
                 float* t1) const {
    for (int i = 0; i < 3; ++i) {
      float inv = 1.f / d[i];
      float tn = (min[i] - o[i]) * inv, tf = (max[i] - o[i]) * inv;
      if (tn > tf) std::swap(tn, tf);
      tf *= 1 + 2 * gamma(3);
      tmin = tn > tmin ? tn : tmin;
      tmax = tf < tmax ? tf : tmax;
      if (tmin > tmax) return false;
    }
    if (t0) *t0 = tmin;
    if (t1) *t1 = tmax;
    return true;
  }
  std::string to_string() const { return "[" + min.to_string() + " .. " + max.to_string() + "]"; }
};

}  // namespace nrlab
