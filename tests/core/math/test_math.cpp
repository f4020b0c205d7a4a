// Vectors, matrices, transforms, frames and bounds.
#include <random>

#include "core/base/error.h"
#include "core/base/format.h"
#include "core/math/bounds.h"
#include "core/math/frame.h"
#include "core/math/transform.h"
#include "tests/testing/testing.h"

namespace nrlab {
namespace {

using testing::expect_near;

TEST(Vector, Basics) {
  Vec3f a(1, 2, 3), b(4, 5, 6);
  EXPECT_EQ(a + b, Vec3f(5, 7, 9));
  EXPECT_FLOAT_EQ(dot(a, b), 32.f);
  EXPECT_EQ(cross(Vec3f(1, 0, 0), Vec3f(0, 1, 0)), Vec3f(0, 0, 1));
  EXPECT_FLOAT_EQ(length(Vec3f(3, 4, 0)), 5.f);
  EXPECT_EQ(max_dimension(Vec3f(1, 7, 3)), 1);
  EXPECT_EQ(format("{}", Vec3f(1, 2, 3)), "[1, 2, 3]");
  EXPECT_FALSE(is_finite(Vec3f(1, std::nanf(""), 0)));
  // Difference-of-products cross keeps precision for nearly parallel vectors.
  Vec3f c = cross(Vec3f(1, 1e-4f, 0), Vec3f(1, 0, 0));
  EXPECT_FLOAT_EQ(c.z, -1e-4f);
}

TEST(Matrix, InverseAndProducts) {
  std::mt19937 rng(1);
  std::uniform_real_distribution<float> u(-2, 2);
  for (int trial = 0; trial < 100; ++trial) {
    Matrix4 m;
    for (auto& row : m.m)
      for (auto& v : row) v = u(rng);
    auto inv = m.inverse();
    ASSERT_TRUE(inv);
    Matrix4 id = m * *inv;
    for (int i = 0; i < 4; ++i)
      for (int j = 0; j < 4; ++j) EXPECT_NEAR(id.m[i][j], i == j ? 1.f : 0.f, 2e-4f);
  }
  Matrix4 singular = Matrix4::identity();
  singular.m[2][2] = 0;
  EXPECT_FALSE(singular.inverse());
  Matrix3 r = Matrix3::from_columns({0, 1, 0}, {-1, 0, 0}, {0, 0, 1});
  EXPECT_FLOAT_EQ(r.determinant(), 1.f);
  expect_near(r * Vec3f(1, 0, 0), Vec3f(0, 1, 0), 1e-7f);
  EXPECT_EQ(Matrix4::from_columns({1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16}).m[0][1],
            5.f);
}

TEST(Transform, PointsVectorsNormals) {
  Transform t = Transform::translate({1, 2, 3}) * Transform::rotate(90, {0, 0, 1}) *
                Transform::scale({2, 1, 1});
  expect_near(t.point({1, 0, 0}), Vec3f(1, 4, 3), 1e-6f);
  expect_near(t.vector({1, 0, 0}), Vec3f(0, 2, 0), 1e-6f);
  expect_near(t.inverse().point(t.point({0.3f, -2, 5})), Vec3f(0.3f, -2, 5), 1e-5f);
  // Normals stay perpendicular to transformed tangents under non-uniform scale.
  Transform s = Transform::scale({4, 1, 1}) * Transform::rotate(30, {0, 1, 1});
  Vec3f tangent(1, -1, 0.5f), n = cross(tangent, Vec3f(0.2f, 1, 0.1f));
  EXPECT_NEAR(dot(s.vector(tangent), s.normal(n)), 0.f, 1e-5f);
  EXPECT_TRUE(Transform::scale({-1, 1, 1}).swaps_handedness());
  EXPECT_FALSE(t.swaps_handedness());
  expect_near(
      Transform::from_quaternion({0, 0, std::sin(kPi / 4), std::cos(kPi / 4)}).vector({1, 0, 0}),
      Vec3f(0, 1, 0), 1e-6f);
  EXPECT_THROW(Transform::scale({0, 1, 1}), InputError);
}

TEST(Transform, LookAtIsOpenGLConvention) {
  Transform t = Transform::look_at({0, 0, 5}, {0, 0, 0}, {0, 1, 0});
  expect_near(t.vector({0, 0, -1}), Vec3f(0, 0, -1), 1e-6f);  // looks towards the target
  expect_near(t.vector({0, 1, 0}), Vec3f(0, 1, 0), 1e-6f);
  expect_near(t.point({0, 0, 0}), Vec3f(0, 0, 5), 1e-6f);
  Transform u = Transform::look_at({1, 2, 3}, {-2, 0, 1}, {0, 1, 0});
  expect_near(u.inverse().point(u.point({0.5f, 0.25f, -3})), Vec3f(0.5f, 0.25f, -3), 1e-5f);
  expect_near(normalize(u.vector({0, 0, -1})), normalize(Vec3f(-3, -2, -2)), 1e-6f);
  EXPECT_THROW(Transform::look_at({0, 0, 0}, {0, 1, 0}, {0, 1, 0}), InputError);
  EXPECT_THROW(Transform::look_at({0, 0, 0}, {0, 0, 0}, {0, 1, 0}), InputError);
}

TEST(Frame, OrthonormalEverywhere) {
  std::mt19937 rng(3);
  std::normal_distribution<float> g;
  for (int i = 0; i < 10000; ++i) {
    Vec3f n = normalize(Vec3f(g(rng), g(rng), g(rng)));
    if (i == 0) n = {0, 0, -1};
    if (i == 1) n = {0, 0, 1};
    Frame f = Frame::from_z(n);
    EXPECT_NEAR(dot(f.s, f.t), 0.f, 1e-5f);
    EXPECT_NEAR(dot(f.s, f.n), 0.f, 1e-5f);
    EXPECT_NEAR(length(f.s), 1.f, 1e-5f);
    EXPECT_NEAR(length(f.t), 1.f, 1e-5f);
    EXPECT_NEAR(dot(cross(f.s, f.t), f.n), 1.f, 1e-5f);  // right-handed
    Vec3f v(g(rng), g(rng), g(rng));
    expect_near(f.to_world(f.to_local(v)), v, 1e-4f);
  }
}

TEST(Bounds, ExpandAndIntersect) {
  Bounds3f b;
  EXPECT_TRUE(b.empty());
  b.expand({-1, -2, -3});
  b.expand({1, 2, 3});
  EXPECT_EQ(b.center(), Vec3f(0, 0, 0));
  EXPECT_FLOAT_EQ(b.max_abs_coordinate(), 3.f);
  float t0, t1;
  EXPECT_TRUE(b.intersect({-5, 0, 0}, {1, 0, 0}, 0, kInfinity, &t0, &t1));
  EXPECT_NEAR(t0, 4.f, 1e-6f);
  EXPECT_NEAR(t1, 6.f, 1e-5f);
  EXPECT_FALSE(b.intersect({-5, 5, 0}, {1, 0, 0}, 0, kInfinity, &t0, &t1));
  // A ray in the plane of a face still counts as touching the box.
  EXPECT_TRUE(b.intersect({-5, 2, 0}, {1, 0, 0}, 0, kInfinity, &t0, &t1));
  EXPECT_FLOAT_EQ(next_float_up(1.f), 1.f + std::numeric_limits<float>::epsilon());
  EXPECT_LT(next_float_down(0.f), 0.f);
}

TEST(Math, NextFloatTowardIsNextFloatUpOrDownBitForBit) {
  const float inf = std::numeric_limits<float>::infinity();
  const float values[] = {0.f, -0.f, 1.f, -1.f, 1e-45f, -1e-45f, 1e-38f, -1e-38f, 3.5e4f, -7e-3f,
                          std::numeric_limits<float>::max(), -std::numeric_limits<float>::max(),
                          inf, -inf};
  const float dirs[] = {1.f, -1.f, 0.f, -0.f, 1e-30f, -inf, std::nanf("")};
  for (float v : values)
    for (float dir : dirs) {
      const float want = dir > 0 ? next_float_up(v) : (dir < 0 ? next_float_down(v) : v);
      EXPECT_EQ(float_to_bits(next_float_toward(v, dir)), float_to_bits(want))
          << "v " << v << " dir " << dir;
    }
}

}  // namespace
}  // namespace nrlab
