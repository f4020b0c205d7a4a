// nrlab-test-labels: unit
// Closest points: the exact point-triangle routine against brute force, rtcPointQuery against
// the analytic distance to a box (exact) and to a sphere (within the tessellation error, with
// rigorous bounds derived below), and instances under non-similarity transforms.
#include <cmath>

#include "core/accel/embree_scene.h"
#include "core/accel/triangle_geometry.h"
#include "tests/core/accel/accel_test_util.h"
#include "tests/testing/testing.h"

namespace nrlab {
namespace {

using testing::make_grid_box;
using testing::make_icosphere;
using testing::make_scene;
using testing::TestRng;

Vec3d random_point(TestRng& rng, double scale) {
  return Vec3d(rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1)) * scale;
}

/// Distance from p to the triangle by dense sampling of its surface (an upper bound that
/// converges to the true distance as the grid refines).
double sampled_distance(const Vec3d& p, const Vec3d& a, const Vec3d& b, const Vec3d& c, int n) {
  double best = kInfinity;
  for (int i = 0; i <= n; ++i)
    for (int j = 0; i + j <= n; ++j) {
      const double u = double(i) / n, v = double(j) / n;
      best = std::min(best, length(a + (b - a) * u + (c - a) * v - p));
    }
  return best;
}

TEST(ClosestPointOnTriangle, MatchesBruteForceInEveryRegion) {
  TestRng rng(1);
  for (int k = 0; k < 300; ++k) {
    const Vec3d a = random_point(rng, 1), b = random_point(rng, 1), c = random_point(rng, 1);
    const Vec3d p = random_point(rng, 2);
    const TrianglePoint q = closest_point_on_triangle(p, a, b, c);
    const double d = length(q.point - p);
    // The result is a point of the triangle with its own barycentrics...
    EXPECT_GE(q.u, -1e-12);
    EXPECT_GE(q.v, -1e-12);
    EXPECT_LE(q.u + q.v, 1 + 1e-12);
    EXPECT_LT(length(a + (b - a) * q.u + (c - a) * q.v - q.point), 1e-12);
    // ...and no sampled point is closer; sampling at spacing h finds a point within h*edge.
    const int n = 200;
    const double s = sampled_distance(p, a, b, c, n);
    const double edge = std::max({length(b - a), length(c - a), length(c - b)});
    EXPECT_LE(d, s + 1e-12) << k;
    EXPECT_GE(d, s - 2.0 * edge / n) << k;
  }
}

TEST(ClosestPointOnTriangle, DegenerateTriangles) {
  const Vec3d p(0.5, 1, 0);
  // Collinear: the closest point of the segment [(0,0,0), (2,0,0)].
  TrianglePoint q = closest_point_on_triangle(p, Vec3d(0, 0, 0), Vec3d(1, 0, 0), Vec3d(2, 0, 0));
  EXPECT_NEAR(length(q.point - Vec3d(0.5, 0, 0)), 0, 1e-15);
  // A single point.
  q = closest_point_on_triangle(p, Vec3d(1, 1, 1), Vec3d(1, 1, 1), Vec3d(1, 1, 1));
  EXPECT_EQ(q.point, Vec3d(1, 1, 1));
  EXPECT_TRUE(std::isfinite(q.u) && std::isfinite(q.v));
}

TEST(TriangleSolidAngle, KnownValuesAndDegenerateCases) {
  constexpr double kPiD = 3.14159265358979323846;
  const Vec3d x(1, 0, 0), y(0, 1, 0), z(0, 0, 1), o(0, 0, 0);
  // An octant's triangle seen from the origin: 4 pi / 8, positive behind the front face.
  EXPECT_NEAR(triangle_solid_angle(o, x, y, z), kPiD / 2, 1e-12);
  EXPECT_NEAR(triangle_solid_angle(o, x, z, y), -kPiD / 2, 1e-12);
  // In the plane, at a vertex, on an edge, on the face: exactly 0, never NaN.
  EXPECT_EQ(triangle_solid_angle(Vec3d(2, -1, 0), x, y, Vec3d(0, 0, 0)), 0.0);
  EXPECT_EQ(triangle_solid_angle(x, x, y, z), 0.0);
  EXPECT_EQ(triangle_solid_angle((x + y) * 0.5, x, y, z), 0.0);
  EXPECT_EQ(triangle_solid_angle((x + y + z) / 3.0, x, y, z), 0.0);
  // Just off the face: the one-sided limits +-2 pi.
  const Vec3d c = (x + y + z) / 3.0, n = normalize(Vec3d(1, 1, 1));
  EXPECT_NEAR(triangle_solid_angle(c - n * 1e-9, x, y, z), 2 * kPiD, 1e-6);
  EXPECT_NEAR(triangle_solid_angle(c + n * 1e-9, x, y, z), -2 * kPiD, 1e-6);
  EXPECT_EQ(triangle_solid_angle(o, x, x, y), 0.0);  // degenerate
}

// --- rtcPointQuery
// ----------------------------------------------------------------------------------

/// Exact distance to the box [lo, hi] (inside: to the nearest face).
float box_distance(const Vec3f& p, const Vec3f& lo, const Vec3f& hi) {
  const Vec3f outside = max(max(lo - p, p - hi), Vec3f(0.f));
  if (max_component(outside) > 0) return length(outside);
  return min_component(min(p - lo, hi - p));
}

TEST(ClosestPoint, BoxExactly) {
  const Vec3f lo(-1.f, -0.5f, 0.f), hi(2.f, 0.5f, 3.f);
  for (bool robust : {false, true}) {
    AccelOptions o;
    o.robust = robust;
    const Mesh box = make_grid_box(lo, hi, 3);
    EmbreeScene accel(make_scene(box), o);
    TestRng rng(2);
    for (int i = 0; i < 5000; ++i) {
      const Vec3f p = rng.in_box(lo - Vec3f(2.f), hi + Vec3f(2.f));
      std::optional<ClosestPoint> cp = accel.closest_point(p);
      ASSERT_TRUE(cp);
      const float d = box_distance(p, lo, hi);
      // Exact up to the float rounding of the result (distances are at most ~6).
      EXPECT_NEAR(cp->distance, d, 4e-7f * std::max(1.f, d)) << p;
      EXPECT_NEAR(length(cp->point - p), cp->distance, 1e-6f);
      // Outside, the closest point is the clamp of p to the box.
      if (!Bounds3f(lo, hi).contains(p)) {
        EXPECT_LT(length(cp->point - max(lo, min(p, hi))), 1e-6f) << p;
      }
      // The reported triangle and barycentrics reproduce the point.
      const Vec3u& t = box.triangles[cp->triangle];
      const Vec3f q = box.positions[t.x] * (1 - cp->barycentrics.x - cp->barycentrics.y) +
                      box.positions[t.y] * cp->barycentrics.x +
                      box.positions[t.z] * cp->barycentrics.y;
      EXPECT_LT(length(q - cp->point), 1e-5f);
    }
  }
}

TEST(ClosestPoint, SphereWithinTheTessellationError) {
  // All icosphere vertices lie on the sphere of radius R, so every mesh point has norm <= R,
  // and every point of triangle T has norm >= the distance h_T of T's plane from the centre;
  // the radial point of the mesh in p's direction has norm in [rho, R] with rho = min h_T.
  // Hence for r = |p|: outside, d in [r - R, r - rho]; inside (r < rho), d in [rho - r, R - r].
  // A triangle with circumradius c_T has h_T = sqrt(R^2 - c_T^2), so rho follows from the
  // largest circumradius; both are computed from the mesh and compared.
  const float R = 2.f;
  const Mesh sphere = make_icosphere(4, R);
  double rho = kInfinity, rho_circum = kInfinity;
  for (const Vec3u& t : sphere.triangles) {
    const Vec3d a = to_double(sphere.positions[t.x]), b = to_double(sphere.positions[t.y]),
                c = to_double(sphere.positions[t.z]);
    const Vec3d n = normalize(cross(b - a, c - a));
    rho = std::min(rho, std::abs(dot(n, a)));
    const double la = length(b - c), lb = length(c - a), lc = length(a - b);
    const double circum = la * lb * lc / (2.0 * length(cross(b - a, c - a)));
    rho_circum = std::min(rho_circum, std::sqrt(double(R) * R - circum * circum));
  }
  EXPECT_NEAR(rho, rho_circum, 1e-6);
  EXPECT_LT(R - rho, 2e-3 * R);  // level 4: the tessellation error is under 0.2% of R
  EmbreeScene accel(make_scene(sphere));
  TestRng rng(3);
  // Float slop: coordinates up to ~3R are rounded to 2^-24 relative.
  const double slop = 1e-6 * R;
  for (int i = 0; i < 5000; ++i) {
    const float r = rng.uniform(0.1f, 3.f) * R;
    const Vec3f p = rng.unit_vector() * r;
    std::optional<ClosestPoint> cp = accel.closest_point(p);
    ASSERT_TRUE(cp);
    const double rp = length(to_double(p)), d = cp->distance;
    if (rp > R) {
      EXPECT_GE(d, rp - R - slop) << p;
      EXPECT_LE(d, rp - rho + slop) << p;
    } else if (rp < rho) {
      EXPECT_GE(d, rho - rp - slop) << p;
      EXPECT_LE(d, R - rp + slop) << p;
    }
    EXPECT_NEAR(std::abs(rp - R), d, (R - rho) + slop);  // the analytic distance
  }
}

TEST(ClosestPoint, MaxDistanceAndNonFinite) {
  EmbreeScene accel(make_scene(make_grid_box(Vec3f(-1.f), Vec3f(1.f))));
  EXPECT_FALSE(accel.closest_point(Vec3f(5.f, 0.f, 0.f), 3.9f));
  std::optional<ClosestPoint> cp = accel.closest_point(Vec3f(5.f, 0.f, 0.f), 4.1f);
  ASSERT_TRUE(cp);
  EXPECT_FLOAT_EQ(cp->distance, 4.f);
  EXPECT_FALSE(accel.closest_point(Vec3f(std::nanf(""), 0.f, 0.f)));
  EXPECT_FALSE(accel.closest_point(Vec3f(0.f), -1.f));
  // On the surface: distance 0.
  cp = accel.closest_point(Vec3f(1.f, 0.25f, -0.5f));
  ASSERT_TRUE(cp);
  EXPECT_EQ(cp->distance, 0.f);
}

TEST(ClosestPoint, InstancesWithNonSimilarityTransforms) {
  // A box used by three instances (so Embree instances them): sheared, anisotropically
  // scaled, mirrored. The answer must match brute force over the world-space triangles.
  Mesh box = make_grid_box(Vec3f(-1.f), Vec3f(1.f), 2);
  Matrix4 shear = Matrix4::identity();
  shear.m[0][1] = 0.8f;
  shear.m[1][2] = -0.4f;
  std::vector<std::pair<int, Transform>> inst = {
      {0, Transform::translate(Vec3f(-3, 0, 0)) * Transform(shear)},
      {0, Transform::translate(Vec3f(3, 0, 0)) * Transform::rotate(30, Vec3f(0, 1, 1)) *
              Transform::scale(Vec3f(0.2f, 2.f, 1.f))},
      {0, Transform::translate(Vec3f(0, 0, 4)) * Transform::scale(Vec3f(-1.f, 1.f, 0.5f))}};
  Scene scene = make_scene({box}, inst);
  AccelOptions flat;
  flat.instancing = InstancingMode::Flatten;
  EmbreeScene instanced(scene), flattened(scene, flat);
  ASSERT_EQ(instanced.instanced_instance_count(), 3u);
  TestRng rng(4);
  for (int i = 0; i < 2000; ++i) {
    const Vec3f p = rng.in_box(Vec3f(-6.f), Vec3f(6.f));
    double best = kInfinity;
    for (const auto& [mesh, xf] : inst)
      for (const Vec3u& t : box.triangles) {
        const TrianglePoint q = closest_point_on_triangle(
            to_double(p), to_double(xf.point(box.positions[t.x])),
            to_double(xf.point(box.positions[t.y])), to_double(xf.point(box.positions[t.z])));
        best = std::min(best, length(q.point - to_double(p)));
      }
    std::optional<ClosestPoint> a = instanced.closest_point(p), b = flattened.closest_point(p);
    ASSERT_TRUE(a && b);
    EXPECT_NEAR(a->distance, best, 2e-6 * std::max(1.0, best)) << p;
    EXPECT_NEAR(b->distance, best, 2e-6 * std::max(1.0, best)) << p;
    // The reported point is on the reported instance's triangle.
    const auto& xf = inst[a->instance].second;
    const Vec3u& t = box.triangles[a->triangle];
    const Vec3f q =
        xf.point(box.positions[t.x] * (1 - a->barycentrics.x - a->barycentrics.y) +
                 box.positions[t.y] * a->barycentrics.x + box.positions[t.z] * a->barycentrics.y);
    EXPECT_LT(length(q - a->point), 1e-5f);
  }
}

}  // namespace
}  // namespace nrlab
