// nrlab-test-labels: unit
// Surface interactions (position, error bound, normals, UVs, facing) and ray spawning without
// self-intersection for scenes scaled from 1e-3 to 1e5 and translated 1e4 from the origin.
#include <cmath>
#include <iterator>
#include <limits>

#include "core/accel/embree_scene.h"
#include "core/accel/interaction.h"
#include "core/scene/mesh_util.h"
#include "tests/core/accel/accel_test_util.h"
#include "tests/testing/testing.h"

namespace nrlab {
namespace {

using testing::make_grid_box;
using testing::make_icosphere;
using testing::make_scene;
using testing::TestRng;

/// One triangle in the plane z = 1 with normals, UVs and material 0.
Mesh one_triangle() {
  Mesh m;
  m.positions = {{0, 0, 1}, {2, 0, 1}, {0, 2, 1}};
  m.normals = {{0, 0, 1}, {1, 0, 1}, {0, 1, 1}};
  m.uvs = {{0, 0}, {1, 0}, {0, 1}};
  m.triangles = {{0, 1, 2}};
  m.material = 0;
  return m;
}

TEST(Interaction, PositionNormalsUvAndFacing) {
  for (bool instanced : {false, true}) {
    const Transform xf =
        Transform::translate(Vec3f(10, -5, 3)) * Transform::rotate(25.f, Vec3f(1, 2, 3));
    std::vector<std::pair<int, Transform>> inst = {{0, xf}};
    if (instanced) inst.push_back({0, Transform::translate(Vec3f(100, 0, 0))});
    EmbreeScene accel(make_scene({one_triangle()}, inst));
    ASSERT_EQ(accel.instanced_instance_count(), instanced ? 2u : 0u);
    // Hit object-space point (0.5, 0.25, 1) from above (object +z).
    const Vec3f target = xf.point(Vec3f(0.5f, 0.25f, 1.f));
    const Vec3f up = normalize(xf.normal(Vec3f(0, 0, 1)));
    Ray ray{target + up * 2.f, -up, 0.f, kInfinity};
    std::optional<Hit> h = accel.intersect(ray);
    ASSERT_TRUE(h);
    EXPECT_EQ(h->instance, 0u);
    EXPECT_EQ(h->triangle, 0u);
    EXPECT_NEAR(h->t, 2.f, 1e-5f);
    EXPECT_NEAR(h->u, 0.25f, 1e-6f);
    EXPECT_NEAR(h->v, 0.125f, 1e-6f);
    SurfaceInteraction si = accel.interaction(ray, *h);
    // The bound holds for the exact point, and is not absurdly loose.
    for (int k = 0; k < 3; ++k) {
      EXPECT_LE(std::abs(si.p[k] - target[k]), si.p_error[k] + 1e-6f) << k;
      EXPECT_LT(si.p_error[k], 1e-4f) << k;
      EXPECT_GT(si.p_error[k], 0.f) << k;
    }
    EXPECT_GT(dot(si.n, up), 0.99999f);
    EXPECT_TRUE(si.front_face);
    EXPECT_NEAR(length(si.shading_n), 1.f, 1e-6f);
    // Shading normal: the interpolation of (0,0,1), (1,0,1), (0,1,1) normalized, transformed.
    Vec3f ns_obj =
        normalize(Vec3f(0, 0, 1) * 0.625f + Vec3f(1, 0, 1) * 0.25f + Vec3f(0, 1, 1) * 0.125f);
    EXPECT_GT(dot(si.shading_n, normalize(xf.normal(ns_obj))), 0.99999f);
    EXPECT_NEAR(si.uv.x, 0.25f, 1e-6f);
    EXPECT_NEAR(si.uv.y, 0.125f, 1e-6f);
    EXPECT_EQ(si.material, 0);
    EXPECT_NEAR(dot(si.wo, up), 1.f, 1e-6f);
    // From below: the back face.
    Ray below{target - up * 2.f, up, 0.f, kInfinity};
    std::optional<Hit> hb = accel.intersect(below);
    ASSERT_TRUE(hb);
    SurfaceInteraction sb = accel.interaction(below, *hb);
    EXPECT_FALSE(sb.front_face);
    EXPECT_GT(dot(sb.n, up), 0.99999f);  // the normal is not flipped towards the ray
  }
}

TEST(Interaction, FallbacksWithoutAttributes) {
  Mesh plain = one_triangle();
  plain.normals.clear();
  plain.uvs.clear();
  Mesh zero_normals = one_triangle();
  zero_normals.normals = {Vec3f(0.f), Vec3f(0.f), Vec3f(0.f)};
  Mesh flipped = one_triangle();
  for (auto& n : flipped.normals) n = -n;
  for (const Mesh& m : {plain, zero_normals, flipped}) {
    EmbreeScene accel(make_scene(m));
    Ray ray{Vec3f(0.5f, 0.25f, 3.f), Vec3f(0, 0, -1), 0.f, kInfinity};
    std::optional<Hit> h = accel.intersect(ray);
    ASSERT_TRUE(h);
    SurfaceInteraction si = accel.interaction(ray, *h);
    EXPECT_TRUE(is_finite(si.shading_n));
    EXPECT_GT(si.shading_n.z, 0.f);  // in the geometric normal's hemisphere
    if (&m == &plain) {
      EXPECT_EQ(si.shading_n, si.n);
      EXPECT_FLOAT_EQ(si.uv.x, h->u);  // barycentrics stand in for missing UVs
      EXPECT_FLOAT_EQ(si.uv.y, h->v);
    }
  }
}

TEST(Interaction, FlatVertexNormalsAreRecognized) {
  // Normals equal (or opposite) to the face normals, or zero: flat. Anything tilted by more
  // than the tolerance, or a mesh without normals: not.
  Mesh box = nrlab::make_box(Vec3f(0.f), Vec3f(1, 2, 3));
  ASSERT_FALSE(box.normals.empty());
  EXPECT_TRUE(vertex_normals_are_flat(box));
  Mesh rotated = box;
  const Transform r = Transform::rotate(37.f, Vec3f(1, 2, 3));
  for (auto& p : rotated.positions) p = r.point(p);
  for (auto& n : rotated.normals) n = normalize(r.normal(n));
  EXPECT_TRUE(vertex_normals_are_flat(rotated)) << "float rounding of a rotation is not a tilt";
  Mesh flipped = one_triangle();
  flipped.normals = {Vec3f(0, 0, -1), Vec3f(0, 0, 2), Vec3f(0.f)};
  EXPECT_TRUE(vertex_normals_are_flat(flipped));
  EXPECT_FALSE(vertex_normals_are_flat(one_triangle()));  // tilted normals (see above)
  Mesh sphere = nrlab::make_icosphere(Vec3f(0.f), 1.f, 2);
  EXPECT_FALSE(vertex_normals_are_flat(sphere));
  Mesh none = box;
  none.normals.clear();
  EXPECT_FALSE(vertex_normals_are_flat(none));
  // A tilt of 1e-5 rad is a normal, not rounding.
  Mesh tilted = flipped;
  tilted.normals = {Vec3f(0, 0, 1), Vec3f(0, 0, 1), normalize(Vec3f(1e-5f, 0, 1))};
  EXPECT_FALSE(vertex_normals_are_flat(tilted));
  // A zero-area triangle is never hit: its normals do not count.
  Mesh with_degenerate = flipped;
  with_degenerate.positions.push_back(Vec3f(5, 5, 5));
  with_degenerate.normals.push_back(Vec3f(1, 0, 0));
  with_degenerate.triangles.push_back(Vec3u(3, 3, 3));
  EXPECT_TRUE(vertex_normals_are_flat(with_degenerate));

  // The accelerator shades a flat mesh with its face normal, bit for bit (interpolating its
  // normals would differ in the last bits at many points); it keeps tilted ones.
  {
    rotated.material = 0;
    EmbreeScene accel(make_scene(rotated));
    TestRng rng(5);
    int hits = 0;
    for (int i = 0; i < 200; ++i) {
      const Vec3f o = rng.unit_vector() * 10.f;
      Ray ray{o, rng.in_ball(0.3f) - o, 0.f, kInfinity};
      std::optional<Hit> h = accel.intersect(ray);
      if (!h) continue;
      ++hits;
      const SurfaceInteraction si = accel.interaction(ray, *h);
      ASSERT_EQ(si.shading_n, si.n) << "ray " << i;
    }
    EXPECT_GT(hits, 150);
  }
  EmbreeScene accel(make_scene(one_triangle()));
  Ray ray{Vec3f(0.5f, 0.25f, 3.f), Vec3f(0, 0, -1), 0.f, kInfinity};
  std::optional<Hit> h = accel.intersect(ray);
  ASSERT_TRUE(h);
  EXPECT_LT(dot(accel.interaction(ray, *h).shading_n, h->normal), 0.999f);
}

TEST(Interaction, MirroredInstanceKeepsOutwardNormals) {
  Mesh sphere = make_icosphere(2);
  for (InstancingMode mode : {InstancingMode::Auto, InstancingMode::Flatten}) {
    AccelOptions o;
    o.instancing = mode;
    Transform mirror = Transform::scale(Vec3f(-1.f, 1.f, 1.f));
    EmbreeScene accel(
        make_scene({sphere}, {{0, mirror}, {0, Transform::translate(Vec3f(5, 0, 0)) * mirror}}), o);
    TestRng rng(3);
    for (int i = 0; i < 200; ++i) {
      Vec3f o_ = rng.unit_vector() * 3.f;
      Ray ray{o_, rng.in_ball(0.3f) - o_, 0.f, kInfinity};
      std::optional<Hit> h = accel.intersect(ray);
      ASSERT_TRUE(h);
      SurfaceInteraction si = accel.interaction(ray, *h);
      EXPECT_TRUE(si.front_face) << to_string(mode);
      EXPECT_GT(dot(si.n, si.p), 0.f);
      EXPECT_GT(dot(si.shading_n, si.n), 0.f);
    }
  }
}

// --- Self-intersection
// ------------------------------------------------------------------------------

/// An icosphere and a box around the origin, plus a mesh used twice (so both the baked and the
/// instanced error paths are exercised), scaled by `scale` and moved by `offset`.
Scene spawn_test_scene(float scale, const Vec3f& offset) {
  std::vector<Mesh> meshes = {make_icosphere(3, 1.f), make_grid_box(Vec3f(-1.f), Vec3f(1.f), 4),
                              make_icosphere(2, 0.5f)};
  const Transform place = Transform::translate(offset) * Transform::scale(scale);
  return make_scene(
      std::move(meshes),
      {{0, place * Transform::translate(Vec3f(-1.5f, 0, 0))},
       {1,
        place * Transform::translate(Vec3f(1.5f, 0, 0)) * Transform::rotate(20.f, Vec3f(1, 1, 1))},
       {2, place * Transform::translate(Vec3f(0, 2, 0)) * Transform::scale(Vec3f(1.f, 0.6f, 1.2f))},
       {2,
        place * Transform::translate(Vec3f(0, -2, 0)) * Transform::rotate(40.f, Vec3f(0, 0, 1))}});
}

struct SpawnCase {
  float scale;
  float offset;
};

class SpawnRay : public ::testing::TestWithParam<std::tuple<SpawnCase, bool>> {};

TEST_P(SpawnRay, NoSelfIntersection) {
  const auto [c, robust] = GetParam();
  const Vec3f offset(c.offset, -0.5f * c.offset, 0.25f * c.offset);
  AccelOptions o;
  o.robust = robust;
  EmbreeScene accel(spawn_test_scene(c.scale, offset), o);
  TestRng rng(static_cast<uint64_t>(c.scale * 1000 + c.offset) + (robust ? 1 : 0));
  const Vec3f centres[] = {{-1.5f, 0, 0}, {1.5f, 0, 0}, {0, 2, 0}, {0, -2, 0}};
  size_t n_surface = 0, n_spawned = 0, self_hits = 0, shadow_self = 0, pair_self = 0;
  std::vector<SurfaceInteraction> previous;
  for (int i = 0; i < 2000; ++i) {
    // A camera-like ray from outside at one of the objects.
    const Vec3f target = centres[i % 4] * c.scale + offset + rng.in_ball(0.8f * c.scale);
    const Vec3f origin = target + rng.unit_vector() * (6.f * c.scale);
    Ray primary{origin, target - origin, 0.f, kInfinity};
    std::optional<Hit> h = accel.intersect(primary);
    if (!h) continue;
    SurfaceInteraction si = accel.interaction(primary, *h);
    ++n_surface;
    // Leave in random directions on both sides (reflection and transmission).
    for (int k = 0; k < 8; ++k) {
      Vec3f n_side = k % 2 ? si.n : -si.n;
      Vec3f w = rng.in_hemisphere(n_side);
      // A few nearly tangent directions: the hardest case.
      if (k >= 6) w = normalize(w + n_side * (-dot(w, n_side) * 0.999f));
      Ray r = spawn_ray(si, w);
      ++n_spawned;
      std::optional<Hit> again = accel.intersect(r);
      if (again && again->instance == si.instance && again->triangle == si.triangle) {
        ++self_hits;
        ADD_FAILURE_AT(__FILE__, __LINE__)
            << "self-hit at t " << again->t << " from " << si.to_string() << " towards " << w;
        if (self_hits > 5) return;
      }
      // Shadow rays towards a point off the surface on the leaving side, when the target
      // (after rounding) is clearly on that side: a target within the error bound of the plane
      // may truly lie behind it.
      const Vec3f to = si.p + w * (0.05f * c.scale);
      const double height = dot(Vec3d(to.x, to.y, to.z) - Vec3d(si.p.x, si.p.y, si.p.z),
                                Vec3d(n_side.x, n_side.y, n_side.z));
      if (height < 8.0 * dot(abs(si.n), si.p_error)) continue;
      Ray s = spawn_ray_to(si, to);
      if (accel.occluded(s)) {
        std::optional<Hit> blocker = accel.intersect(Ray{s.o, s.d, s.tmin, s.tmax});
        if (blocker && blocker->instance == si.instance && blocker->triangle == si.triangle)
          ++shadow_self;
      }
    }
    // Between two points of the same convex object (the icosphere): the segment runs through
    // the inside, so only a self-intersection at either end could block it.
    if (h->instance == 0) {
      for (const SurfaceInteraction& other : previous)
        if (accel.occluded(spawn_ray_to(si, other))) ++pair_self;
      if (previous.size() < 8) previous.push_back(si);
    }
  }
  EXPECT_GT(n_surface, 1500u);
  EXPECT_EQ(self_hits, 0u) << n_spawned << " spawned rays";
  EXPECT_EQ(shadow_self, 0u);
  EXPECT_EQ(pair_self, 0u);
}

// A 1e-3-sized object 1e4 from the origin would be about one float ulp wide: no geometry is
// left to test, so the translation is tested at unit and large scales.
INSTANTIATE_TEST_SUITE_P(
    ScalesAndOffsets, SpawnRay,
    ::testing::Combine(::testing::Values(SpawnCase{1e-3f, 0}, SpawnCase{1, 0}, SpawnCase{1e5f, 0},
                                         SpawnCase{1, 1e4f}, SpawnCase{100, 1e4f},
                                         SpawnCase{1e5f, 1e4f}),
                       ::testing::Bool()),
    [](const ::testing::TestParamInfo<std::tuple<SpawnCase, bool>>& p) {
      const SpawnCase& c = std::get<0>(p.param);
      std::string name = "scale" + std::to_string(static_cast<int>(std::log10(c.scale))) +
                         "_offset" + std::to_string(static_cast<int>(c.offset));
      for (char& ch : name)
        if (ch == '-') ch = 'm';
      return name + (std::get<1>(p.param) ? "_robust" : "_default");
    });

TEST(SpawnRay, AxisAlignedPlaneAtTheOrigin) {
  // The plane z = 0 through the origin: exact coordinates give an error bound of 0 from the
  // interpolation alone, so only the Embree margin keeps spawned rays off the plane.
  Mesh quad;
  quad.positions = {{-1, -1, 0}, {1, -1, 0}, {1, 1, 0}, {-1, 1, 0}};
  quad.triangles = {{0, 1, 2}, {0, 2, 3}};
  quad.material = 0;
  for (bool robust : {false, true}) {
    AccelOptions o;
    o.robust = robust;
    EmbreeScene accel(make_scene(quad), o);
    TestRng rng(8);
    for (int i = 0; i < 2000; ++i) {
      Vec3f target(rng.uniform(-0.9f, 0.9f), rng.uniform(-0.9f, 0.9f), 0.f);
      if (i < 4) target = Vec3f(0.f);  // exactly at the origin, on the shared diagonal
      Ray primary{target + Vec3f(0.1f, 0.2f, 1.f), -Vec3f(0.1f, 0.2f, 1.f), 0.f, kInfinity};
      std::optional<Hit> h = accel.intersect(primary);
      ASSERT_TRUE(h);
      SurfaceInteraction si = accel.interaction(primary, *h);
      EXPECT_GT(si.p_error.z, 0.f);
      for (int k = 0; k < 4; ++k) {
        Vec3f w = rng.in_hemisphere(k % 2 ? si.n : -si.n);
        EXPECT_FALSE(accel.intersect(spawn_ray(si, w)))
            << "robust " << robust << " " << si.to_string();
      }
    }
  }
}

TEST(SpawnRay, OffsetsTowardsTheLeavingSide) {
  SurfaceInteraction si;
  si.p = Vec3f(1.f, 2.f, 3.f);
  si.p_error = Vec3f(1e-3f);
  si.n = Vec3f(0, 0, 1);
  Vec3f up = offset_ray_origin(si, Vec3f(0.3f, 0, 1));
  Vec3f down = offset_ray_origin(si, Vec3f(0.3f, 0, -1));
  EXPECT_GT(up.z, 3.f + 1e-3f);
  EXPECT_LT(down.z, 3.f - 1e-3f);
  EXPECT_EQ(up.x, 1.f);
  Ray to = spawn_ray_to(si, Vec3f(1, 2, 10));
  EXPECT_FLOAT_EQ(to.tmax, 1.f - kShadowEpsilon);
  EXPECT_NEAR(to.at(1.f).z, 10.f, 1e-5f);
}

TEST(SpawnRay, NextFloatsTowardIsNextFloatTowardPerComponent) {
  // The vector form (SSE4.1 where the build has it) against the scalar one, every pair of
  // special values in every lane, with different values in the other lanes.
  const float inf = std::numeric_limits<float>::infinity();
  const float values[] = {0.f, -0.f, 1.f, -1.f, 1e-45f, -1e-45f, 1e-38f, -1e-38f, 3.5e4f, -7e-3f,
                          std::numeric_limits<float>::max(), -std::numeric_limits<float>::max(),
                          inf, -inf, std::nanf("")};
  const float dirs[] = {1.f, -1.f, 0.f, -0.f, 1e-30f, -inf, inf, std::nanf("")};
  const size_t nv = std::size(values), nd = std::size(dirs);
  int checked = 0;
  for (size_t i = 0; i < nv; ++i)
    for (size_t j = 0; j < nd; ++j) {
      const Vec3f v(values[i], values[(i + 3) % nv], values[(i + 7) % nv]);
      const Vec3f dir(dirs[j], dirs[(j + 1) % nd], dirs[(j + 5) % nd]);
      const Vec3f got = next_floats_toward(v, dir);
      for (int c = 0; c < 3; ++c) {
        ASSERT_EQ(float_to_bits(got[c]), float_to_bits(next_float_toward(v[c], dir[c])))
            << "lane " << c << " v " << v[c] << " dir " << dir[c];
        ++checked;
      }
    }
  EXPECT_EQ(checked, static_cast<int>(3 * nv * nd));
}

}  // namespace
}  // namespace nrlab
