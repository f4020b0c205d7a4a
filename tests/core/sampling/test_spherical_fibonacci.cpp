// Spherical Fibonacci point sets: the points, and the O(1) nearest-point inverse against a
// brute-force search for many set sizes and directions (random, polar, axes).
#include <cmath>
#include <vector>

#include "core/sampling/pcg32.h"
#include "core/sampling/warp.h"
#include "tests/testing/testing.h"

namespace nrlab {
namespace {

TEST(SphericalFibonacci, Points) {
  for (int n : {1, 2, 10, 1000}) {
    float last_z = 2;
    for (int i = 0; i < n; ++i) {
      Vec3f p = spherical_fibonacci_point(i, n);
      EXPECT_NEAR(length(p), 1.f, 1e-6f);
      // z_i = 1 - (2i + 1) / n decreases from the north to the south pole.
      EXPECT_NEAR(p.z, 1 - (2.0 * i + 1) / n, 1e-6);
      EXPECT_LT(p.z, last_z);
      last_z = p.z;
    }
  }
  // Consecutive azimuths differ by the golden angle 2 pi (1 - 1 / golden ratio).
  Vec3f a = spherical_fibonacci_point(10, 100), b = spherical_fibonacci_point(11, 100);
  double dphi = std::atan2(a.x * b.y - a.y * b.x, a.x * b.x + a.y * b.y);
  EXPECT_NEAR(std::abs(dphi), 2 * 3.14159265358979 * (1 - 0.6180339887498949), 1e-5);
  NR_EXPECT_THROW_MSG(spherical_fibonacci_point(5, 5), InternalError, "i < n");
}

/// Squared distances from `d` to all points of the n-point set, and the nearest index.
int brute_force_nearest(const std::vector<Vec3f>& points, const Vec3f& d, double& best) {
  best = 1e30;
  int index = -1;
  for (size_t i = 0; i < points.size(); ++i) {
    double d2 = sqr(double(points[i].x) - d.x) + sqr(double(points[i].y) - d.y) +
                sqr(double(points[i].z) - d.z);
    if (d2 < best) {
      best = d2;
      index = static_cast<int>(i);
    }
  }
  return index;
}

void check_nearest(const std::vector<Vec3f>& points, const Vec3f& d) {
  const int n = static_cast<int>(points.size());
  double best = 0;
  int expected = brute_force_nearest(points, d, best);
  int got = spherical_fibonacci_nearest(d, n);
  ASSERT_GE(got, 0);
  ASSERT_LT(got, n);
  if (got == expected) return;
  // A different index is only acceptable for a tie up to float round-off of the points.
  const Vec3f& p = points[static_cast<size_t>(got)];
  double d2 = sqr(double(p.x) - d.x) + sqr(double(p.y) - d.y) + sqr(double(p.z) - d.z);
  EXPECT_NEAR(std::sqrt(d2), std::sqrt(best), 1e-6)
      << "n " << n << " direction " << d << ": got " << got << ", nearest is " << expected;
}

std::vector<Vec3f> fibonacci_points(int n) {
  std::vector<Vec3f> pts;
  for (int i = 0; i < n; ++i) pts.push_back(spherical_fibonacci_point(i, n));
  return pts;
}

/// A random direction within about `cap` point spacings (in z) of a pole.
Vec3f near_pole(Pcg32& rng, int n, float cap, bool north) {
  float one_minus_z = std::min(2.f, rng.next_float() * cap * 2.f / static_cast<float>(n));
  float z = 1 - one_minus_z, r = std::sqrt(one_minus_z * (2 - one_minus_z));
  float phi = 6.2831853f * rng.next_float();
  return {r * std::cos(phi), r * std::sin(phi), north ? z : -z};
}

TEST(SphericalFibonacci, NearestMatchesBruteForce) {
  Pcg32 rng(12, 34);
  std::vector<int> sizes;
  for (int n = 1; n <= 100; ++n) sizes.push_back(n);
  for (int n : {127, 128, 129, 610, 987, 1000, 4096, 12345, 65536, 100000, 1 << 20})
    sizes.push_back(n);
  for (int n : sizes) {
    auto points = fibonacci_points(n);
    const int trials = n <= 100 ? 300 : (n <= 100000 ? 100 : 20);
    for (int t = 0; t < trials; ++t) {
      check_nearest(points, square_to_uniform_sphere({rng.next_float(), rng.next_float()}));
      // Near the poles the lattice is most distorted: within 10 and within 2 point spacings.
      check_nearest(points, near_pole(rng, n, t % 2 ? 10.f : 2.f, t % 3 != 0));
    }
    // The poles and axes exactly, and the points themselves.
    for (Vec3f d : {Vec3f(0, 0, 1), Vec3f(0, 0, -1), Vec3f(1, 0, 0), Vec3f(-1, 0, 0),
                    Vec3f(0, 1, 0), Vec3f(0, -1, 0)})
      check_nearest(points, d);
    for (int i = 0; i < n; i += std::max(1, n / 97))
      EXPECT_EQ(spherical_fibonacci_nearest(points[static_cast<size_t>(i)], n), i);
  }
  // Any non-zero length works.
  EXPECT_EQ(spherical_fibonacci_nearest(Vec3f(0, 0, 5), 100), 0);
  EXPECT_EQ(spherical_fibonacci_nearest(Vec3f(0, 0, -0.1f), 100), 99);
  NR_EXPECT_THROW_MSG(spherical_fibonacci_nearest(Vec3f(0, 0, 0), 100), InternalError, "direction");
}

}  // namespace
}  // namespace nrlab
