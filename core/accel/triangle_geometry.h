// Exact point-triangle geometry in double precision, shared by the closest-point queries and
// the generalized winding number: the closest point on a triangle (Ericson's Voronoi-region
// method, "Real-Time Collision Detection" section 5.1.5) and the signed solid angle a triangle
// subtends (Van Oosterom and Strackee 1983). Neither needs Embree.
#pragma once

#include "core/math/vector.h"

namespace nrlab {

/// A point on a triangle (a, b, c) with its barycentrics: point = (1-u-v) a + u b + v c.
struct TrianglePoint {
  Vec3d point;
  double u = 0, v = 0;
};

/// The point of the closed triangle (a, b, c) closest to `p`. Degenerate triangles (zero
/// area: repeated or collinear vertices) are handled as the union of their edges.
TrianglePoint closest_point_on_triangle(const Vec3d& p, const Vec3d& a, const Vec3d& b,
                                        const Vec3d& c);

/// The point of the segment [a, b] closest to `p`, as a + s (b - a) with s in [0, 1] (s = 0
/// when a == b).
Vec3d closest_point_on_segment(const Vec3d& p, const Vec3d& a, const Vec3d& b, double* s = nullptr);

/// Signed solid angle (steradians, in [-2 pi, 2 pi]) of the triangle (a, b, c) seen from `p`:
/// positive when p is on the side the counter-clockwise normal (b-a) x (c-a) points away from,
/// i.e. behind the front face, so a closed outward-oriented mesh sums to 4 pi inside.
/// Exactly 0 when p lies in the triangle's plane within rounding (on the triangle this is the
/// average of the two one-sided limits +-2 pi), and at a vertex or on an edge: never NaN.
double triangle_solid_angle(const Vec3d& p, const Vec3d& a, const Vec3d& b, const Vec3d& c);

/// Vec3f -> Vec3d.
inline Vec3d to_double(const Vec3f& v) {
  return {v.x, v.y, v.z};
}

}  // namespace nrlab
