// nrlab-test-labels: unit
// Inside/outside: the generalized winding number (reference) and the multi-ray parity vote,
// on random points and on a grid that puts query points and rays exactly on vertices and
// edges; the camera-inside-a-closed-object check.
#include <cmath>

#include "core/accel/embree_scene.h"
#include "core/accel/winding_number.h"
#include "tests/core/accel/accel_test_util.h"
#include "tests/testing/testing.h"

namespace nrlab {
namespace {

using testing::make_grid_box;
using testing::make_icosphere;
using testing::make_scene;
using testing::make_torus;
using testing::TestRng;

TEST(WindingNumber, OneInsideZeroOutsideOfClosedMeshes) {
  const Mesh sphere = make_icosphere(2, 1.f);
  const Mesh torus = make_torus(2.f, 0.6f, 24, 12);
  TestRng rng(1);
  for (int i = 0; i < 300; ++i) {
    const Vec3f in = rng.in_ball(0.9f), out = rng.unit_vector() * rng.uniform(1.05f, 5.f);
    EXPECT_NEAR(winding_number(sphere, Transform(), in), 1.0, 1e-9);
    EXPECT_NEAR(winding_number(sphere, Transform(), out), 0.0, 1e-9);
  }
  // Torus: the hole is outside, the tube inside.
  EXPECT_NEAR(winding_number(torus, Transform(), Vec3f(0.f)), 0.0, 1e-9);
  EXPECT_NEAR(winding_number(torus, Transform(), Vec3f(2.f, 0.f, 0.f)), 1.0, 1e-9);
  EXPECT_NEAR(winding_number(torus, Transform(), Vec3f(0.f, -2.1f, 0.3f)), 1.0, 1e-9);
  // Transforms, including a mirror (orientation kept) and a shear.
  Matrix4 shear = Matrix4::identity();
  shear.m[0][2] = 0.7f;
  for (const Transform& xf :
       {Transform::scale(Vec3f(-1.f, 2.f, 1.f)), Transform::translate(Vec3f(1e4f, 0, 0)),
        Transform(shear) * Transform::rotate(70, Vec3f(1, 0, 1))}) {
    const Vec3f c = xf.point(Vec3f(0.1f, 0.2f, -0.3f));
    EXPECT_NEAR(winding_number(sphere, xf, c), 1.0, 1e-6) << xf.to_string();
    EXPECT_NEAR(winding_number(sphere, xf, xf.point(Vec3f(0, 0, 2))), 0.0, 1e-6);
  }
  // An open mesh (one face of a box missing) gives a fractional value, never NaN.
  Mesh open = make_grid_box(Vec3f(-1.f), Vec3f(1.f));
  open.triangles.pop_back();
  open.triangles.pop_back();
  const double w = winding_number(open, Transform(), Vec3f(0.f));
  EXPECT_GT(w, 0.7);
  EXPECT_LT(w, 0.9);  // 5/6 of the box's faces remain
}

TEST(WindingNumber, ExactlyOnTheSurface) {
  const Mesh box = make_grid_box(Vec3f(-1.f), Vec3f(1.f), 2);
  // On a face: half. On an edge: a quarter. At a corner: an eighth (the interior angles).
  EXPECT_NEAR(winding_number(box, Transform(), Vec3f(1.f, 0.3f, -0.2f)), 0.5, 1e-9);
  EXPECT_NEAR(winding_number(box, Transform(), Vec3f(1.f, 0.f, 0.f)), 0.5, 1e-9);  // a grid vertex
  EXPECT_NEAR(winding_number(box, Transform(), Vec3f(1.f, 1.f, 0.4f)), 0.25, 1e-9);
  EXPECT_NEAR(winding_number(box, Transform(), Vec3f(1.f, 1.f, 1.f)), 0.125, 1e-9);
}

TEST(WindingNumber, CameraInsideAClosedObject) {
  Scene room = make_scene(make_grid_box(Vec3f(-5.f), Vec3f(5.f), 1));
  const Vec3f camera(0.5f, 1.f, 4.f), outside(0.5f, 1.f, 6.f);
  EXPECT_NEAR(winding_number(room, camera), 1.0, 1e-9);
  EXPECT_NEAR(winding_number(room, outside), 0.0, 1e-9);
  EmbreeScene accel(room);
  EXPECT_NEAR(accel.winding_number(0, camera), 1.0, 1e-9);
  EXPECT_TRUE(accel.inside(camera, InsideMethod::WindingNumber));
  EXPECT_TRUE(accel.inside(camera, InsideMethod::RayParity));
  EXPECT_FALSE(accel.inside(outside, InsideMethod::RayParity));
}

/// A sphere, a torus and an instanced box (used twice, once mirrored): disjoint closed meshes.
Scene vote_scene() {
  std::vector<Mesh> meshes = {make_icosphere(2, 1.f, Vec3f(-3.f, 0, 0)),
                              make_torus(1.5f, 0.5f, 24, 12),
                              make_grid_box(Vec3f(-0.7f), Vec3f(0.7f), 2)};
  return make_scene(
      std::move(meshes),
      {{0, Transform()},
       {1, Transform::translate(Vec3f(2.f, 0, 0))},
       {2, Transform::translate(Vec3f(0, 3.f, 0)) * Transform::rotate(30, Vec3f(1, 1, 1))},
       {2, Transform::translate(Vec3f(0, -3.f, 0)) * Transform::scale(Vec3f(-1, 1, 1))}});
}

TEST(InsideByParity, AgreesWithTheWindingNumberOnRandomPoints) {
  Scene scene = vote_scene();
  for (bool robust : {true, false}) {
    AccelOptions o;
    o.robust = robust;
    EmbreeScene accel(scene, o);
    TestRng rng(robust ? 2 : 3);
    int disagree = 0, n_inside = 0, fallbacks = 0;
    for (int i = 0; i < 3000; ++i) {
      // Half the points close to the surface (within 1e-4 of a surface point), but not within
      // 1e-5 of it: closer than that the side is decided by rounding (vertices at |x| ~ 3 are
      // rounded to 2.4e-7, and the baked or instance-transformed triangles Embree sees differ
      // from the double-precision ones of the winding number by about as much).
      Vec3f p = rng.in_box(Vec3f(-5, -5, -2), Vec3f(5, 5, 2));
      if (i % 2) {
        std::optional<ClosestPoint> cp = accel.closest_point(p);
        p = cp->point + rng.unit_vector() * 1e-4f;
        if (accel.closest_point(p)->distance < 1e-5f) continue;
      }
      const double w = accel.winding_number(p);
      ASSERT_TRUE(std::abs(w) < 1e-6 || std::abs(w - 1) < 1e-6) << p << " w " << w;
      const InsideVote v = accel.inside_by_parity(p);
      disagree += v.inside != (w > 0.5);
      n_inside += w > 0.5;
      fallbacks += v.used_winding_number;
    }
    EXPECT_EQ(disagree, 0) << "robust " << robust;
    EXPECT_GT(n_inside, 500);
    EXPECT_LT(fallbacks, 30);
  }
}

TEST(InsideByParity, GridThroughVerticesAndEdges) {
  // A box whose vertices lie on the grid of step 0.5; query points on the grid of step 0.25
  // include its vertices, edge and face points (distance 0) and points whose rays along grid
  // directions pass exactly through vertices and edges.
  const Mesh box = make_grid_box(Vec3f(-1.f), Vec3f(1.f), 4);
  EmbreeScene accel(make_scene(box), [] {
    AccelOptions o;
    o.robust = true;
    return o;
  }());
  // Directions through lattice points: along diagonals (vertices) and face diagonals (edges).
  const std::vector<Vec3f> lattice_dirs = {{1, 1, 1}, {1, 1, 0},  {1, 0.5f, 0}, {-1, 2, 1},
                                           {1, 0, 0}, {0, -1, 1}, {2, 1, 2}};
  int on_surface = 0, checked = 0, ambiguous = 0;
  for (int i = -6; i <= 6; ++i)
    for (int j = -6; j <= 6; ++j)
      for (int k = -6; k <= 6; ++k) {
        const Vec3f p(0.25f * i, 0.25f * j, 0.25f * k);
        const std::optional<ClosestPoint> cp = accel.closest_point(p);
        const double w = accel.winding_number(p);
        ASSERT_TRUE(std::isfinite(w)) << p;
        ASSERT_TRUE(w > -1e-9 && w < 1 + 1e-9) << p;
        const InsideVote fixed = accel.inside_by_parity(p);
        const InsideVote aligned = accel.inside_by_parity(p, lattice_dirs);
        ambiguous += aligned.ambiguous_rays;
        if (cp->distance == 0.f) {
          ++on_surface;  // no defined side; only "no crash, no NaN"
          continue;
        }
        ++checked;
        const bool inside = w > 0.5;
        EXPECT_NEAR(w, inside ? 1.0 : 0.0, 1e-9) << p;
        EXPECT_EQ(fixed.inside, inside) << p;
        EXPECT_EQ(aligned.inside, inside) << p;
      }
  EXPECT_EQ(on_surface, 6 * 9 * 9 - 12 * 9 + 8);  // lattice points on the box surface
  EXPECT_GT(checked, 1500);
  EXPECT_GT(ambiguous, 1000);  // the aligned rays really did pass through vertices and edges
}

TEST(InsideByParity, CrossingsThroughAVertexAndAnEdge) {
  EmbreeScene accel(make_scene(make_grid_box(Vec3f(-1.f), Vec3f(1.f), 2)), [] {
    AccelOptions o;
    o.robust = true;
    return o;
  }());
  // Through the corner (1, 1, 1), through the edge point (1, 1, 0), through a face interior.
  RayCrossings corner = accel.count_crossings(Vec3f(0.f), Vec3f(1, 1, 1));
  RayCrossings edge = accel.count_crossings(Vec3f(0.f), Vec3f(1, 1, 0));
  RayCrossings face = accel.count_crossings(Vec3f(0.f), Vec3f(1, 0.3f, 0.2f));
  EXPECT_TRUE(corner.ambiguous);
  EXPECT_TRUE(edge.ambiguous);
  EXPECT_GE(corner.crossings, 1);
  EXPECT_GE(edge.crossings, 1);
  EXPECT_FALSE(face.ambiguous);
  EXPECT_EQ(face.crossings, 1);
  // From outside through both walls.
  RayCrossings through = accel.count_crossings(Vec3f(-3, 0.1f, 0.2f), Vec3f(1, 0, 0));
  EXPECT_FALSE(through.ambiguous);
  EXPECT_EQ(through.crossings, 2);
  // The vote discards the ambiguous rays and still decides.
  const std::vector<Vec3f> dirs = {{1, 1, 1}, {1, 1, 0}, {1, 0.3f, 0.2f}};
  InsideVote v = accel.inside_by_parity(Vec3f(0.f), dirs);
  EXPECT_TRUE(v.inside);
  EXPECT_EQ(v.ambiguous_rays, 2);
  EXPECT_EQ(v.inside_votes, 1);
  EXPECT_FALSE(v.used_winding_number);
}

}  // namespace
}  // namespace nrlab
