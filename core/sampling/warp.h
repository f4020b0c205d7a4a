// Warps from the unit square to the domains a renderer samples (Mitsuba 3's warp.h naming):
// square_to_X(u) maps u in [0, 1)^2 to X, square_to_X_pdf(p) is the density of the result
// with respect to X's natural measure, and X_to_square(p) is the inverse.
//
// Conventions:
//  - Directions are unit vectors in a local frame with +z up (core/math/frame.h); azimuth phi
//    is measured from +x towards +y. Densities are per unit solid angle.
//  - The disk is the unit disk in the plane; its density is per unit area.
//  - Triangle samples are barycentric coordinates (b0, b1) with b2 = 1 - b0 - b1; the density
//    is per unit area of the (b0, b1) triangle (area 1/2), so 2; divide by the triangle's
//    area for a density per unit world area.
//  - Every pdf is 0 outside its domain. Every inverse returns u in [0, 1)^2.
//  - The inverses round-trip inverse(sample(u)) == u up to float round-off for every u in
//    [0, 1 - 2^-24]^2, except where the warp itself is not one-to-one: the azimuth u.y of the
//    sphere's pole z = 1 (u.x = 0) and of the cone's axis (u.x = 0), which the inverse sets to 0.
//    The azimuth seam (u.y near 0 and near 1) is kept apart: the sign of the tiny y of a
//    point just below u.y = 1 is computed exactly.
#pragma once

#include "core/math/vector.h"

namespace nrlab {

// --- Disk ------------------------------------------------------------------------------------

/// (sin a, cos a) for |a| <= pi/4 by the minimax polynomials of Cephes' sinf/cosf (within 1
/// or 2 ulps there), for samplers that need both at a few nanoseconds rather than libm's calls.
inline Vec2f sin_cos_quarter_pi(float a) {
  const float a2 = a * a;
  const float s =
      a + a * a2 * (-1.6666654611e-1f + a2 * (8.3321608736e-3f + a2 * -1.9515295891e-4f));
  const float c =
      1.f - 0.5f * a2 +
      a2 * a2 *
          (4.166664568298827e-2f + a2 * (-1.388731625493765e-3f + a2 * 2.443315711809948e-5f));
  return {s, c};
}

/// Shirley and Chiu 1997's concentric map: squares around the centre to circles, so nearby
/// u stay nearby (strata stay compact) and the map is one-to-one up to the boundary.
/// Inline and branch-free (the wedge test is a coin toss a branch would mispredict).
inline Vec2f square_to_uniform_disk_concentric(Vec2f u) {
  // Map to [-1, 1)^2 (exact in float) and handle the centre, where the angle is undefined.
  const float ox = 2 * u.x - 1, oy = 2 * u.y - 1;
  if (ox == 0 && oy == 0) return {0, 0};
  // The square's concentric rings become circles: the larger coordinate is the radius r, the
  // ratio of the two the angle a within a 90-degree wedge. In the wedge around the x axis
  // the point is r (cos a, sin a); around the y axis the angle is pi/2 - a, i.e.
  // r (sin a, cos a).
  const bool x_wedge = std::abs(ox) > std::abs(oy);
  const float r = x_wedge ? ox : oy;
  const float a = kPiOver4 * ((x_wedge ? oy : ox) / r);
  const Vec2f sc = sin_cos_quarter_pi(a);
  return x_wedge ? Vec2f(r * sc.y, r * sc.x) : Vec2f(r * sc.x, r * sc.y);
}
/// The inverse of square_to_uniform_disk_concentric for a point of the unit disk.
Vec2f uniform_disk_to_square_concentric(Vec2f p);
/// 1/pi inside the unit disk, 0 outside.
float square_to_uniform_disk_concentric_pdf(Vec2f p);

// --- Hemisphere (z >= 0) ---------------------------------------------------------------------

/// Uniform over the hemisphere: z = u.x, phi = 2 pi u.y.
Vec3f square_to_uniform_hemisphere(Vec2f u);
Vec2f uniform_hemisphere_to_square(const Vec3f& w);
/// 1 / (2 pi) for z >= 0, else 0.
float square_to_uniform_hemisphere_pdf(const Vec3f& w);

/// Cosine-weighted (Malley's method): the concentric disk point lifted to the hemisphere.
inline Vec3f square_to_cosine_hemisphere(Vec2f u) {
  // Malley: a uniform disk point projected up onto the hemisphere has density cos / pi.
  const Vec2f d = square_to_uniform_disk_concentric(u);
  const float z = safe_sqrt(1 - d.x * d.x - d.y * d.y);
  return {d.x, d.y, z};
}
Vec2f cosine_hemisphere_to_square(const Vec3f& w);
/// cos(theta) / pi for z >= 0, else 0.
float square_to_cosine_hemisphere_pdf(const Vec3f& w);

// --- Sphere ----------------------------------------------------------------------------------

/// Uniform over the sphere: z = 1 - 2 u.x, phi = 2 pi u.y (u.x = 0 is the pole +z).
Vec3f square_to_uniform_sphere(Vec2f u);
Vec2f uniform_sphere_to_square(const Vec3f& w);
/// 1 / (4 pi).
float square_to_uniform_sphere_pdf(const Vec3f& w);

// --- Cone around +z --------------------------------------------------------------------------

/// Uniform over the directions within angle theta_max of +z, given cos_theta_max in [-1, 1):
/// cos(theta) = 1 - u.x (1 - cos_theta_max), phi = 2 pi u.y. Accurate for narrow cones: the
/// offset 1 - cos(theta) is never formed by cancellation.
Vec3f square_to_uniform_cone(Vec2f u, float cos_theta_max);
Vec2f uniform_cone_to_square(const Vec3f& w, float cos_theta_max);
/// 1 / (2 pi (1 - cos_theta_max)) inside the cone, 0 outside.
float square_to_uniform_cone_pdf(const Vec3f& w, float cos_theta_max);

// --- Triangle --------------------------------------------------------------------------------

/// Heitz 2019, "A low-distortion map between triangle and square": the square is cut along
/// its diagonal and each half sheared onto the triangle, a piecewise-linear bijection with a
/// simple exact inverse (unlike the classic sqrt map, whose inverse is singular at a vertex).
/// Returns barycentrics (b0, b1).
inline Vec2f square_to_uniform_triangle(Vec2f u) {
  // Above the diagonal, halve u.x and shear u.y down; below it, the mirror image. Selected
  // without a branch: which side a sample falls on is a coin flip the CPU cannot predict.
  const float b0 = 0.5f * u.x, b1 = 0.5f * u.y;
  const bool above = u.y > u.x;
  return {above ? b0 : u.x - b1, above ? u.y - b0 : b1};
}
/// The inverse for barycentrics (b0, b1) with b0, b1 >= 0 and b0 + b1 <= 1.
Vec2f uniform_triangle_to_square(Vec2f b);
/// 2 inside the triangle b0, b1 >= 0, b0 + b1 <= 1, else 0.
float square_to_uniform_triangle_pdf(Vec2f b);

// --- Spherical Fibonacci point sets ----------------------------------------------------------

/// Point i of the n-point spherical Fibonacci set (Keinert et al. 2015): z_i = 1 - (2i+1)/n,
/// phi_i = 2 pi frac(i / golden ratio). Nearly uniform: every point owns about 4 pi / n sr.
/// Needs 0 <= i < n.
Vec3f spherical_fibonacci_point(int i, int n);

/// The index of the point of the n-point set nearest to `dir` (any non-zero vector), in O(1)
/// (Keinert et al. 2015's inverse mapping): in (phi, z) the points form a lattice whose
/// locally best basis is a pair of consecutive Fibonacci index steps; the nearest point is a
/// corner of the lattice cell that contains dir. Computed in double precision, it agrees with
/// a brute-force search in the tests (every n up to 100 and larger ones, poles included).
int spherical_fibonacci_nearest(const Vec3f& dir, int n);

}  // namespace nrlab
