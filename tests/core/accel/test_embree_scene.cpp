// nrlab-test-labels: unit
// EmbreeDevice, AccelOptions and EmbreeScene ray queries: watertightness, rays through
// vertices and edges, grazing and invalid rays, single versus batched APIs, instancing versus
// flattening, degenerate triangles.
#include <atomic>
#include <cmath>
#include <cstdio>

#include <embree3/rtcore.h>

#include "core/accel/embree_device.h"
#include "core/accel/embree_scene.h"
#include "core/base/log.h"
#include "core/base/parallel.h"
#include "core/base/stats.h"
#include "core/base/version.h"
#include "core/config/config.h"
#include "tests/core/accel/accel_test_util.h"
#include "tests/testing/testing.h"

namespace nrlab {
namespace {

using testing::make_grid_box;
using testing::make_icosphere;
using testing::make_scene;
using testing::TestRng;

AccelOptions options(bool robust, BatchApi api = BatchApi::Auto) {
  AccelOptions o;
  o.robust = robust;
  o.batch_api = api;
  return o;
}

/// Smallest distance from the origin to the plane of any triangle: every point inside this
/// radius is inside a convex mesh around the origin.
float inscribed_radius(const Mesh& m) {
  float r = kInfinity;
  for (const Vec3u& t : m.triangles) {
    Vec3f n =
        normalize(cross(m.positions[t.y] - m.positions[t.x], m.positions[t.z] - m.positions[t.x]));
    r = std::min(r, std::abs(dot(n, m.positions[t.x])));
  }
  return r;
}

// --- Device and options
// -----------------------------------------------------------------------------

TEST(EmbreeDevice, CreatesWithThreadCountAndRegistersVersion) {
  EmbreeDevice device(1);
  EXPECT_EQ(device.threads(), 1);
  EXPECT_EQ(device.config(), "threads=1");
  EXPECT_NE(device.handle(), nullptr);
  EXPECT_NE(device.to_string().find("3.13"), std::string::npos) << device.to_string();
  bool registered = false;
  for (const auto& [name, version] : component_versions())
    registered |= name == "embree" && version == RTC_VERSION_STRING;
  EXPECT_TRUE(registered);
  EXPECT_EQ(EmbreeDevice::shared()->threads(), num_threads());
  EXPECT_EQ(EmbreeDevice::shared(), EmbreeDevice::shared());
}

TEST(EmbreeDevice, ErrorsBecomeExceptionsWithEmbreesMessage) {
  std::vector<std::string> logged;
  set_log_sink([&](LogLevel, std::string_view m) { logged.emplace_back(m); });
  EmbreeDevice device(1);
  EXPECT_NO_THROW(device.throw_if_error("doing nothing"));
  // An invalid geometry type: Embree reports through the callback installed at creation.
  RTCGeometry g = rtcNewGeometry(device.handle(), static_cast<RTCGeometryType>(12345));
  EXPECT_EQ(g, nullptr);
  EXPECT_EQ(device.error_count(), 1u);
  NR_EXPECT_THROW_MSG(
      device.throw_if_error("creating a bogus geometry"), InternalError,
      "Embree failed while creating a bogus geometry: RTC_ERROR_UNKNOWN: invalid geometry type");
  EXPECT_NO_THROW(device.throw_if_error("after clearing"));
  EXPECT_NE(device.last_error().find("invalid geometry type"), std::string::npos);
  set_log_sink({});
  ASSERT_EQ(logged.size(), 1u);
  EXPECT_NE(logged[0].find("invalid geometry type"), std::string::npos) << logged[0];
  // A configuration Embree rejects is the user's input.
  NR_EXPECT_THROW_MSG(EmbreeDevice(1, "verbose=abc"), InputError,
                      "rtcNewDevice(\"threads=1,verbose=abc\") failed");
}

TEST(AccelOptions, FromConfig) {
  Config c = Config::parse("robust: true\nbuild_quality: high\n", "accel.yaml", "test");
  AccelOptions o = AccelOptions::from_config(c);
  EXPECT_TRUE(o.robust);
  EXPECT_EQ(o.build_quality, BuildQuality::High);
  EXPECT_NO_THROW(c.check_unused());
  AccelOptions d = AccelOptions::from_config(Config());
  EXPECT_FALSE(d.robust);
  EXPECT_EQ(d.build_quality, BuildQuality::Medium);
  Config bad = Config::parse("build_quality: hihg\n", "accel.yaml", "test");
  NR_EXPECT_THROW_MSG(AccelOptions::from_config(bad), ConfigError, "did you mean 'high'");
  Config bad_type = Config::parse("robust: 3\n", "accel.yaml", "test");
  EXPECT_THROW(AccelOptions::from_config(bad_type), ConfigError);
  EXPECT_NE(o.to_string().find("robust true"), std::string::npos);
}

// --- Watertightness
// ----------------------------------------------------------------------------------

class Watertight : public ::testing::TestWithParam<bool> {};

TEST_P(Watertight, MillionRaysFromInsideAllHit) {
  const bool robust = GetParam();
  Mesh sphere = make_icosphere(3, 1.f);
  const float inner = inscribed_radius(sphere);
  EmbreeScene accel(make_scene(sphere), options(robust));
  constexpr size_t kRays = 1'000'000;
  std::vector<Ray> rays(kRays);
  TestRng rng(robust ? 11 : 12);
  for (size_t i = 0; i < kRays; ++i) {
    // A tenth of the origins sit just below the surface, where grazing hits are likely.
    float radius = i % 10 == 0 ? 0.999f * inner : 0.99f * inner;
    rays[i] = Ray{rng.in_ball(radius), rng.unit_vector(), 0.f, kInfinity};
  }
  std::vector<std::optional<Hit>> hits(kRays);
  accel.intersect(rays, hits);
  size_t misses = 0, bad_t = 0;
  for (size_t i = 0; i < kRays; ++i) {
    if (!hits[i]) {
      ++misses;
      continue;
    }
    // The exit point lies between the inscribed and the circumscribed sphere.
    float r = length(rays[i].at(hits[i]->t));
    if (!(r > inner * 0.9999f && r < 1.0001f)) ++bad_t;
  }
  EXPECT_EQ(misses, 0u) << (robust ? "robust" : "default") << " mode leaked";
  EXPECT_EQ(bad_t, 0u);
  // The single-ray API on a tenth of them.
  size_t single_misses = 0;
  for (size_t i = 0; i < kRays; i += 10) single_misses += accel.intersect(rays[i]) ? 0 : 1;
  EXPECT_EQ(single_misses, 0u);
}

INSTANTIATE_TEST_SUITE_P(Modes, Watertight, ::testing::Values(false, true),
                         [](const ::testing::TestParamInfo<bool>& p) {
                           return p.param ? "Robust" : "Default";
                         });

TEST(EmbreeScene, RaysThroughVerticesAndEdgesHit) {
  Mesh sphere = make_icosphere(2, 1.f);
  for (bool robust : {false, true}) {
    EmbreeScene accel(make_scene(sphere), options(robust));
    size_t n = 0, misses = 0, occlusion_misses = 0;
    auto aim = [&](const Vec3f& target) {
      // From the centre, from an inside point and from outside, exactly at the target.
      for (const Vec3f& o :
           {Vec3f(0.f), Vec3f(0.1f, -0.2f, 0.15f), target * 3.f + Vec3f(0.5f, 0.25f, 0.f)}) {
        Ray r{o, target - o, 0.f, kInfinity};
        ++n;
        if (!accel.intersect(r)) ++misses;
        if (!accel.occluded(r)) ++occlusion_misses;
      }
    };
    for (const Vec3f& v : sphere.positions) aim(v);
    for (const Vec3u& t : sphere.triangles) {
      aim((sphere.positions[t.x] + sphere.positions[t.y]) * 0.5f);
      aim((sphere.positions[t.x] + sphere.positions[t.y] * 3.f) * 0.25f);
    }
    if (robust) {
      EXPECT_EQ(misses, 0u) << n << " rays";
      EXPECT_EQ(occlusion_misses, 0u) << n << " rays";
    } else {
      // Embree's default kernel is not watertight at exact edges and vertices: about 2% of
      // these rays slip through (measured: 45 of 2406). Use robust mode where that matters.
      EXPECT_LE(misses, n / 20) << n << " rays";
      EXPECT_LE(occlusion_misses, n / 20) << n << " rays";
      std::printf("default mode: %zu of %zu rays aimed exactly at vertices and edges missed\n",
                  misses, n);
    }
  }
}

// --- Grazing and invalid rays
// --------------------------------------------------------------------------

TEST(EmbreeScene, GrazingRaysInAFacePlane) {
  // Documented outcome: a ray lying in the plane of a face never hits that face (Embree's
  // determinant is 0), but it may hit the faces it crosses at the shared edge, with a finite
  // t and normal. A ray just above the face misses the box entirely.
  Mesh box = make_grid_box(Vec3f(-1.f), Vec3f(1.f), 2);
  for (bool robust : {false, true}) {
    EmbreeScene accel(make_scene(box), options(robust));
    // In the plane z = 1, through the face's interior and along its edge line y = 1.
    for (float y : {0.25f, 0.f, 1.f}) {
      Ray r{Vec3f(-3.f, y, 1.f), Vec3f(1.f, 0.f, 0.f), 0.f, kInfinity};
      std::optional<Hit> h = accel.intersect(r);
      if (h) {
        EXPECT_TRUE(std::isfinite(h->t) && is_finite(h->normal)) << h->to_string();
        EXPECT_GE(h->t, 2.f - 1e-5f);
        EXPECT_LE(h->t, 4.f + 1e-5f);
        // Never the top face itself (normal +z).
        EXPECT_LT(h->normal.z, 0.5f) << h->to_string();
      }
      SurfaceInteraction si = h ? accel.interaction(r, *h) : SurfaceInteraction{};
      EXPECT_TRUE(is_finite(si.p) && is_finite(si.n));
    }
    Ray above{Vec3f(-3.f, 0.25f, next_float_up(1.f)), Vec3f(1.f, 0.f, 0.f), 0.f, kInfinity};
    EXPECT_FALSE(accel.intersect(above));
    EXPECT_FALSE(accel.occluded(above));
  }
}

TEST(EmbreeScene, InvalidRaysMissWithoutReachingEmbree) {
  EmbreeScene accel(make_scene(make_grid_box(Vec3f(-1.f), Vec3f(1.f))));
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const Vec3f o(0.f, 0.f, -5.f), d(0.f, 0.f, 1.f);
  std::vector<Ray> rays = {
      {Vec3f(nan, 0, -5), d, 0, kInfinity},
      {o, Vec3f(0, nan, 1), 0, kInfinity},
      {Vec3f(kInfinity, 0, -5), d, 0, kInfinity},
      {o, Vec3f(0, 0, kInfinity), 0, kInfinity},
      {o, Vec3f(0.f), 0, kInfinity},
      {o, d, 2.f, 1.f},
      {o, d, nan, kInfinity},
      {o, d, 0, nan},
      {o, d, -1.f, kInfinity},
      {o, d, kInfinity, kInfinity},
  };
  const auto n_invalid = static_cast<int64_t>(rays.size());
  rays.push_back({o, d, 0.f, kInfinity});  // one good ray, which hits
  EmbreeScene::flush_thread_counters();
  const int64_t invalid_before = counter("embree.invalid_rays").value();
  for (size_t i = 0; i + 1 < rays.size(); ++i) {
    EXPECT_FALSE(accel.intersect(rays[i])) << i;
    EXPECT_FALSE(accel.occluded(rays[i])) << i;
  }
  EmbreeScene::flush_thread_counters();
  EXPECT_EQ(counter("embree.invalid_rays").value() - invalid_before, 2 * n_invalid);
  for (BatchApi api : {BatchApi::Auto, BatchApi::Stream, BatchApi::Packet}) {
    EmbreeScene batched(make_scene(make_grid_box(Vec3f(-1.f), Vec3f(1.f))), options(false, api));
    std::vector<std::optional<Hit>> hits(rays.size());
    std::vector<uint8_t> occ(rays.size(), 7);
    const int64_t before = counter("embree.invalid_rays").value();
    const int64_t rays_before = counter("embree.rays").value();
    batched.intersect(rays, hits);
    batched.occluded(rays, occ);
    EXPECT_EQ(counter("embree.invalid_rays").value() - before, 2 * n_invalid);
    EXPECT_EQ(counter("embree.rays").value() - rays_before, 1);
    for (size_t i = 0; i + 1 < rays.size(); ++i) {
      EXPECT_FALSE(hits[i]) << i;
      EXPECT_EQ(occ[i], 0) << i;
    }
    ASSERT_TRUE(hits.back());
    EXPECT_FLOAT_EQ(hits.back()->t, 4.f);
    EXPECT_EQ(occ.back(), 1);
  }
}

// --- Single versus batched, instanced versus flattened
// -----------------------------------------------

/// Spheres and boxes; mesh 0 is used by three instances (one mirrored, one sheared).
Scene mixed_scene() {
  std::vector<Mesh> meshes = {make_icosphere(3, 1.f), make_grid_box(Vec3f(-1.f), Vec3f(1.f), 3),
                              make_icosphere(2, 0.5f, Vec3f(0.f, 3.f, 0.f))};
  Matrix4 shear = Matrix4::identity();
  shear.m[0][1] = 0.5f;
  shear.m[2][0] = -0.3f;
  std::vector<std::pair<int, Transform>> instances = {
      {0, Transform::translate(Vec3f(-3.f, 0.f, 0.f))},
      {0, Transform::translate(Vec3f(3.f, 0.f, 0.f)) * Transform::scale(Vec3f(1.f, -0.7f, 1.3f))},
      {0, Transform::translate(Vec3f(0.f, 0.f, 3.f)) * Transform(shear) *
              Transform::rotate(30.f, Vec3f(1, 1, 0))},
      {1, Transform::translate(Vec3f(0.f, -3.f, 0.f)) * Transform::rotate(10.f, Vec3f(0, 0, 1))},
      {2, Transform()},
  };
  return make_scene(std::move(meshes), instances);
}

/// Random origins around mixed_scene(); half the rays aim near an object's centre, half
/// anywhere.
std::vector<Ray> random_rays(size_t n, uint64_t seed) {
  TestRng rng(seed);
  const Vec3f centres[] = {{-3, 0, 0}, {3, 0, 0}, {0, 0, 3}, {0, -3, 0}, {0, 3, 0}};
  std::vector<Ray> rays(n);
  for (size_t i = 0; i < n; ++i) {
    Vec3f o = rng.in_box(Vec3f(-6.f), Vec3f(6.f));
    Vec3f d = i % 2 ? rng.unit_vector() : centres[i / 2 % 5] + rng.in_ball(1.2f) - o;
    rays[i] = Ray{o, d, 0.f, kInfinity};
  }
  return rays;
}

/// Same hit up to the rounding of different traversal kernels: the same triangle, or a
/// neighbour when the ray passes within rounding of an edge; t and normal close.
/// `uv_tolerance`: baked (rounded world-space) vertices and instance-transformed rays give
/// barycentrics that differ by more than the kernels do, most at grazing angles.
void expect_same_hit(const std::optional<Hit>& a, const std::optional<Hit>& b, size_t i,
                     size_t* triangle_mismatch, float uv_tolerance = 1e-4f) {
  ASSERT_EQ(a.has_value(), b.has_value()) << "ray " << i;
  if (!a) return;
  EXPECT_EQ(a->instance, b->instance) << "ray " << i;
  EXPECT_NEAR(a->t, b->t, 1e-4f * std::max(1.f, a->t)) << "ray " << i;
  if (a->triangle != b->triangle) {
    ++*triangle_mismatch;
    return;
  }
  EXPECT_NEAR(a->u, b->u, uv_tolerance) << "ray " << i;
  EXPECT_NEAR(a->v, b->v, uv_tolerance) << "ray " << i;
  EXPECT_GT(dot(a->normal, b->normal), 0.9999f) << "ray " << i;
}

TEST(EmbreeScene, SingleAndBatchedAgree) {
  Scene scene = mixed_scene();
  std::vector<Ray> rays = random_rays(20000, 5);
  for (bool robust : {false, true}) {
    for (BatchApi api : {BatchApi::Auto, BatchApi::Stream, BatchApi::Packet}) {
      // Packets after streams on a scene with instances: the order that hangs a coherent
      // rtcOccluded16 in Embree 3.13.5 unless the flag is dropped (see embree_queries.cpp).
      EmbreeScene accel(scene, options(robust, api));
      for (bool coherent : {false, true}) {
        std::vector<std::optional<Hit>> hits(rays.size());
        std::vector<uint8_t> occ(rays.size());
        accel.intersect(rays, hits, coherent);
        accel.occluded(rays, occ, coherent);
        size_t mismatch = 0, n_hits = 0;
        for (size_t i = 0; i < rays.size(); ++i) {
          std::optional<Hit> single = accel.intersect(rays[i]);
          expect_same_hit(single, hits[i], i, &mismatch);
          EXPECT_EQ(occ[i], accel.occluded(rays[i]) ? 1 : 0) << i;
          EXPECT_EQ(occ[i], single ? 1 : 0) << i;
          n_hits += single ? 1 : 0;
        }
        EXPECT_GT(n_hits, rays.size() / 4);
        EXPECT_LE(mismatch, 2u) << to_string(api) << " robust " << robust;
      }
    }
  }
}

TEST(EmbreeScene, InstancedAndFlattenedAgree) {
  Scene scene = mixed_scene();
  AccelOptions flat;
  flat.instancing = InstancingMode::Flatten;
  EmbreeScene instanced(scene), flattened(scene, flat);
  EXPECT_EQ(instanced.instanced_instance_count(), 3u);
  EXPECT_EQ(instanced.baked_instance_count(), 2u);
  EXPECT_EQ(flattened.instanced_instance_count(), 0u);
  EXPECT_EQ(instanced.triangle_count(), flattened.triangle_count());
  std::vector<Ray> rays = random_rays(50000, 6);
  std::vector<std::optional<Hit>> a(rays.size()), b(rays.size());
  instanced.intersect(rays, a);
  flattened.intersect(rays, b);
  size_t mismatch = 0, n_hits = 0;
  for (size_t i = 0; i < rays.size(); ++i) {
    expect_same_hit(a[i], b[i], i, &mismatch, 2e-3f);
    n_hits += a[i] ? 1 : 0;
  }
  EXPECT_GT(n_hits, rays.size() / 4);
  EXPECT_LE(mismatch, 5u);
  // The mirrored instance keeps outward normals on both paths: rays from outside see fronts.
  for (size_t i = 0; i < rays.size(); ++i)
    if (a[i] && a[i]->instance == 1 && length(rays[i].o - Vec3f(3, 0, 0)) > 1.5f) {
      EXPECT_LT(dot(rays[i].d, a[i]->normal), 0.f) << i;
    }
}

TEST(EmbreeScene, BoundsAndCounts) {
  EmbreeScene accel(mixed_scene());
  Bounds3f b = accel.bounds();
  EXPECT_LT(b.min.x, -3.9f);
  EXPECT_GT(b.max.x, 3.9f);
  EXPECT_GT(accel.build_seconds(), 0.0);
  EXPECT_NE(accel.to_string().find("instanced"), std::string::npos);
  const int64_t before = counter("embree.rays").value();
  std::vector<Ray> rays = random_rays(1000, 3);
  std::vector<std::optional<Hit>> hits(rays.size());
  accel.intersect(rays, hits);
  EXPECT_EQ(counter("embree.rays").value() - before, 1000);
}

// --- Degenerate and invalid geometry
// -----------------------------------------------------------------

TEST(EmbreeScene, DegenerateTrianglesAreSkippedAndIndicesStayRight) {
  Mesh m;
  m.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {2, 0, 0}, {1, 1, 0}, {3, 0, 0}};
  m.triangles = {
      {0, 0, 1},  // repeated vertex
      {0, 1, 2},  // good
      {0, 1, 3},  // collinear
      {1, 3, 4},  // good
      {2, 2, 2},  // a point
      {3, 5, 4},  // good
  };
  Mesh tiny = make_grid_box(Vec3f(0.f), Vec3f(1e-30f), 1);  // every edge squares to zero in float
  for (bool instanced : {false, true}) {
    std::vector<std::pair<int, Transform>> inst = {{0, Transform()}, {1, Transform()}};
    if (instanced) inst.push_back({0, Transform::translate(Vec3f(0, 0, 5))});
    EmbreeScene accel(make_scene({m, tiny}, inst));
    EXPECT_EQ(accel.degenerate_triangle_count(), (instanced ? 6u : 3u) + 12u);
    // Aim at each good triangle's centroid: the hit names the original triangle index.
    for (uint32_t t : {1u, 3u, 5u}) {
      const Vec3u& tri = m.triangles[t];
      Vec3f c = (m.positions[tri.x] + m.positions[tri.y] + m.positions[tri.z]) / 3.f;
      std::optional<Hit> h =
          accel.intersect(Ray{c + Vec3f(0, 0, 1), Vec3f(0, 0, -1), 0, kInfinity});
      ASSERT_TRUE(h);
      EXPECT_EQ(h->triangle, t);
      EXPECT_EQ(h->instance, 0u);
      std::optional<ClosestPoint> cp = accel.closest_point(c + Vec3f(0, 0, 0.5f));
      ASSERT_TRUE(cp);
      EXPECT_EQ(cp->triangle, t);
      EXPECT_NEAR(cp->distance, 0.5f, 1e-6f);
    }
    // Random rays at the degenerate geometry never crash or report it.
    std::vector<Ray> rays = random_rays(2000, 9);
    std::vector<std::optional<Hit>> hits(rays.size());
    accel.intersect(rays, hits);
    for (const auto& h : hits)
      if (h) {
        EXPECT_TRUE(h->triangle == 1 || h->triangle == 3 || h->triangle == 5) << h->to_string();
      }
  }
}

TEST(EmbreeScene, EmptyAndBrokenScenes) {
  Scene empty;
  EmbreeScene accel(empty);
  EXPECT_EQ(accel.triangle_count(), 0u);
  EXPECT_FALSE(accel.intersect(Ray{Vec3f(0.f), Vec3f(0, 0, 1), 0, kInfinity}));
  EXPECT_FALSE(accel.closest_point(Vec3f(0.f)));
  Scene bad = make_scene(make_grid_box(Vec3f(-1.f), Vec3f(1.f)));
  bad.instances[0].mesh = 3;
  NR_EXPECT_THROW_MSG(EmbreeScene{bad}, InputError, "refers to mesh 3");
  Scene bad_index = make_scene(make_grid_box(Vec3f(-1.f), Vec3f(1.f)));
  bad_index.meshes[0].triangles[0].y = 999;
  NR_EXPECT_THROW_MSG(EmbreeScene{bad_index}, InputError, "refers to vertex 999");
}

TEST(EmbreeScene, ConcurrentQueriesFromManyThreads) {
  EmbreeScene accel(mixed_scene());
  std::vector<Ray> rays = random_rays(20000, 21);
  std::vector<std::optional<Hit>> expected(rays.size());
  accel.intersect(rays, expected);
  std::atomic<int> wrong{0};
  parallel_for(static_cast<int64_t>(rays.size()), 64, [&](int64_t b, int64_t e, int) {
    for (int64_t i = b; i < e; ++i) {
      auto h = accel.intersect(rays[static_cast<size_t>(i)]);
      if (h.has_value() != expected[static_cast<size_t>(i)].has_value()) ++wrong;
    }
  });
  EXPECT_EQ(wrong.load(), 0);
}

}  // namespace
}  // namespace nrlab
