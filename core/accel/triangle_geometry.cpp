#include "core/accel/triangle_geometry.h"

#include <cmath>
#include <limits>

namespace nrlab {

Vec3d closest_point_on_segment(const Vec3d& p, const Vec3d& a, const Vec3d& b, double* s_out) {
  const Vec3d ab = b - a;
  const double len2 = dot(ab, ab);
  double s = len2 > 0 ? clamp(dot(p - a, ab) / len2, 0.0, 1.0) : 0.0;
  if (s_out) *s_out = s;
  return a + ab * s;
}

namespace {

/// The closest point on the three edges of a degenerate triangle.
TrianglePoint closest_on_edges(const Vec3d& p, const Vec3d& a, const Vec3d& b, const Vec3d& c) {
  double s_ab, s_ac, s_bc;
  const Vec3d q_ab = closest_point_on_segment(p, a, b, &s_ab);
  const Vec3d q_ac = closest_point_on_segment(p, a, c, &s_ac);
  const Vec3d q_bc = closest_point_on_segment(p, b, c, &s_bc);
  const double d_ab = length_squared(p - q_ab), d_ac = length_squared(p - q_ac),
               d_bc = length_squared(p - q_bc);
  if (d_ab <= d_ac && d_ab <= d_bc) return {q_ab, s_ab, 0.0};
  if (d_ac <= d_bc) return {q_ac, 0.0, s_ac};
  return {q_bc, 1.0 - s_bc, s_bc};
}

}  // namespace

TrianglePoint closest_point_on_triangle(const Vec3d& p, const Vec3d& a, const Vec3d& b,
                                        const Vec3d& c) {
  const Vec3d ab = b - a, ac = c - a;
  if (length_squared(cross(ab, ac)) == 0) return closest_on_edges(p, a, b, c);

  // Vertex region of a: p projects behind both edges leaving a.
  const Vec3d ap = p - a;
  const double d1 = dot(ab, ap), d2 = dot(ac, ap);
  if (d1 <= 0 && d2 <= 0) return {a, 0.0, 0.0};
  // Vertex region of b.
  const Vec3d bp = p - b;
  const double d3 = dot(ab, bp), d4 = dot(ac, bp);
  if (d3 >= 0 && d4 <= d3) return {b, 1.0, 0.0};
  // Edge region of ab: the signed area of (p, a, b) projected on the plane is <= 0.
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) {
    const double s = d1 / (d1 - d3);
    return {a + ab * s, s, 0.0};
  }
  // Vertex region of c.
  const Vec3d cp = p - c;
  const double d5 = dot(ab, cp), d6 = dot(ac, cp);
  if (d6 >= 0 && d5 <= d6) return {c, 0.0, 1.0};
  // Edge region of ac.
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) {
    const double s = d2 / (d2 - d6);
    return {a + ac * s, 0.0, s};
  }
  // Edge region of bc.
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) {
    const double s = (d4 - d3) / ((d4 - d3) + (d5 - d6));
    return {b + (c - b) * s, 1.0 - s, s};
  }
  // Face region: barycentrics from the three signed areas.
  const double sum = va + vb + vc;
  // A sliver whose area vanished in rounding: its edges are the triangle.
  if (!(sum > 0) || !std::isfinite(sum)) return closest_on_edges(p, a, b, c);
  const double u = vb / sum, v = vc / sum;
  return {a + ab * u + ac * v, u, v};
}

double triangle_solid_angle(const Vec3d& p, const Vec3d& a_in, const Vec3d& b_in,
                            const Vec3d& c_in) {
  const Vec3d a = a_in - p, b = b_in - p, c = c_in - p;
  const double det = dot(a, cross(b, c));
  // In-plane filter: the triple product of exact inputs is accurate to (7 + 56 eps) eps times
  // its permanent (Shewchuk's orient3d bound A); 16 eps also covers the rounding of the
  // subtractions above. Below it the sign of det means nothing: p is in the plane (at a vertex,
  // on an edge, on the face or outside it in-plane), where the solid angle is 0 or the two
  // one-sided limits +-2 pi average to 0. Without this, atan2(+-0, -x) returns +-pi at random.
  const double permanent = std::abs(a.x) * (std::abs(b.y * c.z) + std::abs(b.z * c.y)) +
                           std::abs(a.y) * (std::abs(b.z * c.x) + std::abs(b.x * c.z)) +
                           std::abs(a.z) * (std::abs(b.x * c.y) + std::abs(b.y * c.x));
  constexpr double kEps = std::numeric_limits<double>::epsilon();
  if (std::abs(det) <= 16 * kEps * permanent) return 0.0;
  const double la = length(a), lb = length(b), lc = length(c);
  const double denom = la * lb * lc + dot(a, b) * lc + dot(a, c) * lb + dot(b, c) * la;
  // det = a . (b x c) > 0 when p is behind the counter-clockwise front face.
  return 2.0 * std::atan2(det, denom);
}

}  // namespace nrlab
