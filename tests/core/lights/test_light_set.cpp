// nrlab-test-labels: unit
// LightSet: light order and kinds, powers against their documented definitions, the
// power-proportional choice, the (instance, triangle) -> area light map (zero-area and
// non-emissive triangles are no lights), one-sided emission against core/accel's hit normals,
// input errors, counters, and a set that outlives its scene.
#include <bit>
#include <cmath>
#include <set>

#include "core/accel/embree_scene.h"
#include "core/base/error.h"
#include "core/base/format.h"
#include "core/base/stats.h"
#include "core/lights/light.h"
#include "core/scene/primitives.h"
#include "tests/core/lights/light_test_util.h"
#include "tests/testing/testing.h"

namespace nrlab::testing {
namespace {

/// A 2 x 2 texture of one value.
int add_constant_texture(Scene& scene, float value) {
  Texture t;
  t.name = "constant";
  t.image = std::make_shared<Image>(2, 2, 3, value);
  scene.textures.push_back(t);
  return static_cast<int>(scene.textures.size() - 1);
}

/// Every kind of light: two one-sided quad triangles, a scaled two-sided triangle, a textured
/// quad, a point, a spot, a directional light and a constant environment.
Scene all_kinds_scene() {
  Scene s;
  add_emitter(s, make_quad({0, 0, 2}, {0, 0, -1}, {0.5f, 0.4f}), Rgb(1, 2, 3), false);
  add_emitter(s, triangle_mesh({0, 0, 0}, {1, 0, 0}, {0, 1, 0}), Rgb(2.f), true,
              Transform::translate({3, 0, 0}) * Transform::scale(2));
  add_emitter(s, make_quad({-2, 0, 0}, {1, 0, 0}, {1, 1}), Rgb(1.f), false);
  s.materials[2].emission_strength = 3;
  s.materials[2].emission_texture.texture = add_constant_texture(s, 0.5f);
  Light point, spot, sun;
  point.type = Light::Type::Point;
  point.position = {0, 3, 0};
  point.intensity = Rgb(2.f);
  spot.type = Light::Type::Spot;
  spot.position = {0, -3, 0};
  spot.direction = {0, 1, 0};
  spot.intensity = Rgb(3, 2, 1);
  spot.inner_cone_deg = 10;
  spot.outer_cone_deg = 30;
  sun.type = Light::Type::Directional;
  sun.direction = normalize(Vec3f(1, -1, 0));
  sun.intensity = Rgb(0.5f);
  s.lights = {point, spot, sun};
  s.environment.type = Environment::Type::Constant;
  s.environment.radiance = Rgb(0.1f, 0.2f, 0.3f);
  return s;
}

float mean(const Rgb& c) {
  return (c.x + c.y + c.z) / 3;
}

void expect_rgb_near(const Rgb& a, const Rgb& b, float rel, const char* what) {
  for (int c = 0; c < 3; ++c)
    EXPECT_NEAR(a[c], b[c], rel * std::abs(b[c]) + 1e-12f) << what << " channel " << c;
}

TEST(LightSet, OrderKindsAndDocumentedPowers) {
  const Scene scene = all_kinds_scene();
  LightSet lights(scene);
  ASSERT_EQ(lights.size(), 2u + 1 + 2 + 3 + 1);
  EXPECT_EQ(lights.area_light_count(), 5u);
  const LightKind kinds[] = {
      LightKind::Area, LightKind::Area,        LightKind::Area,
      LightKind::Area, LightKind::Area,        LightKind::Point,
      LightKind::Spot, LightKind::Directional, LightKind::ConstantEnvironment};
  for (size_t i = 0; i < lights.size(); ++i) EXPECT_EQ(lights.kind(i), kinds[i]) << i;
  EXPECT_EQ(lights.environment_index(), 8);

  // The definitions of light.h's file comment, computed from the scene.
  const float r = scene.bounds().bounding_radius();
  const float quad_tri = 0.5f * 0.5f * 0.4f, big_tri = 0.5f * 4.f, tex_tri = 0.5f;
  const float cos_i = std::cos(radians(10)), cos_o = std::cos(radians(30));
  const Rgb expected[] = {
      Rgb(1, 2, 3) * (kPi * quad_tri),
      Rgb(1, 2, 3) * (kPi * quad_tri),
      Rgb(2.f) * (2 * kPi * big_tri),
      Rgb(1.5f) * (kPi * tex_tri),
      Rgb(1.5f) * (kPi * tex_tri),
      Rgb(2.f) * (4 * kPi),
      Rgb(3, 2, 1) * (2 * kPi * (1 - 0.5f * (cos_i + cos_o))),
      Rgb(0.5f) * (kPi * r * r),
      Rgb(0.1f, 0.2f, 0.3f) * (4 * kPi * kPi * r * r),
  };
  double total = 0;
  for (const Rgb& p : expected) total += mean(p);
  double pmf_sum = 0;
  for (size_t i = 0; i < lights.size(); ++i) {
    expect_rgb_near(lights.power(i), expected[i], 1e-5f, "power");
    EXPECT_NEAR(lights.choice_pmf(i), mean(expected[i]) / total, 1e-6) << i;
    pmf_sum += lights.choice_pmf(i);
  }
  EXPECT_NEAR(pmf_sum, 1.0, 1e-6);
  const std::string text = lights.to_string();
  EXPECT_NE(text.find("5 area"), std::string::npos) << text;
  EXPECT_NE(text.find("1 constant_environment"), std::string::npos) << text;
}

TEST(LightSet, ChooseFollowsThePmf) {
  const Scene scene = all_kinds_scene();
  LightSet lights(scene);
  // A fine grid of u: each light's share of the grid is its pmf to within a grid step.
  const int n = 1 << 16;
  std::vector<int> count(lights.size(), 0);
  for (int i = 0; i < n; ++i) {
    auto c = lights.choose((static_cast<float>(i) + 0.5f) / n);
    ASSERT_TRUE(c.has_value());
    EXPECT_EQ(c->second, lights.choice_pmf(c->first));
    ++count[c->first];
  }
  for (size_t l = 0; l < lights.size(); ++l)
    EXPECT_NEAR(double(count[l]) / n, lights.choice_pmf(l), 2.0 / n) << l;
  // The ends of the unit interval.
  EXPECT_TRUE(lights.choose(0.f).has_value());
  EXPECT_TRUE(lights.choose(kOneMinusEpsilon).has_value());
}

TEST(LightSet, ZeroPowerLightsAreNeverChosenUnlessAllAre) {
  Scene scene;
  add_emitter(scene, make_quad({0, 0, 0}, {0, 0, 1}, {1, 1}), Rgb(1.f), false);
  Light dark;
  dark.type = Light::Type::Point;
  dark.intensity = Rgb(0.f);
  scene.lights.push_back(dark);
  LightSet lights(scene);
  EXPECT_EQ(lights.choice_pmf(2), 0.f);
  for (int i = 0; i < 1000; ++i) EXPECT_NE(lights.choose(i / 1000.f)->first, 2u);

  Scene all_dark;
  all_dark.lights = {dark, dark};
  LightSet uniform(all_dark);
  EXPECT_FLOAT_EQ(uniform.choice_pmf(0), 0.5f);
  // A zero-power light gives no sample.
  EXPECT_FALSE(uniform.sample_li(0, {Vec3f(1.f)}, {0.5f, 0.5f}).has_value());
}

TEST(LightSet, EmptySet) {
  LightSet lights{Scene()};
  EXPECT_TRUE(lights.empty());
  EXPECT_FALSE(lights.choose(0.3f).has_value());
  EXPECT_EQ(lights.environment_index(), -1);
  EXPECT_EQ(lights.environment_radiance({0, 0, 1}), Rgb(0.f));
  EXPECT_EQ(lights.environment_pdf({0, 0, 1}), 0.f);
  EXPECT_EQ(lights.area_light_index(0, 0), -1);
}

// --- The area light map ------------------------------------------------------------------------

TEST(LightSet, AreaLightIndexMapsEveryEmissiveTriangleAndOnlyThose) {
  // Mesh 0 (emissive, placed twice, once mirrored): a good triangle, one with a repeated
  // vertex, one with collinear vertices, another good one. Mesh 1 is not emissive. Mesh 2 is
  // emissive but so small that its area underflows a float.
  Scene scene;
  Mesh m;
  m.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {2, 0, 0}, {1, 1, 0}};
  m.triangles = {{0, 1, 2}, {0, 1, 1}, {0, 1, 3}, {1, 4, 2}};
  const uint32_t a = add_emitter(scene, m, Rgb(1.f), false);
  Instance mirrored = scene.instances[a];
  mirrored.world_from_object = Transform::translate({0, 0, 3}) * Transform::scale(Vec3f(1, 1, -1));
  scene.instances.push_back(mirrored);
  Mesh plain = make_quad({0, 0, -2}, {0, 0, 1}, {1, 1});
  scene.materials.push_back(Material());
  plain.material = static_cast<int>(scene.materials.size() - 1);
  scene.meshes.push_back(plain);
  scene.instances.push_back({"plain", static_cast<int>(scene.meshes.size() - 1), Transform()});
  add_emitter(scene, triangle_mesh({0, 0, 0}, {1e-23f, 0, 0}, {0, 1e-23f, 0}), Rgb(1.f), true);
  LightSet lights(scene);

  std::set<int64_t> seen;
  for (uint32_t i = 0; i < scene.instances.size(); ++i) {
    const Mesh& mesh = scene.meshes[static_cast<size_t>(scene.instances[i].mesh)];
    for (uint32_t t = 0; t < mesh.triangles.size(); ++t) {
      const int64_t l = lights.area_light_index(i, t);
      const bool is_light = (i == 0 || i == 1) && (t == 0 || t == 3);
      EXPECT_EQ(l >= 0, is_light) << "instance " << i << " triangle " << t;
      if (l < 0) continue;
      EXPECT_TRUE(seen.insert(l).second) << "light " << l << " mapped twice";
      ASSERT_EQ(lights.kind(static_cast<size_t>(l)), LightKind::Area);
      // The light is that triangle: its samples lie in it.
      const auto p = world_triangle(scene, i, t);
      for (int k = 0; k < 16; ++k) {
        auto s = lights.sample_li(static_cast<size_t>(l), {Vec3f(0.3f, 0.3f, 1.5f)},
                                  {(k + 0.5f) / 16, 0.37f});
        ASSERT_TRUE(s.has_value());
        const Vec3d c = cross(Vec3d(p[1] - p[0]), Vec3d(p[2] - p[0]));
        EXPECT_NEAR(dot(Vec3d(s->p_light) - Vec3d(p[0]), c), 0, 1e-6);
        EXPECT_TRUE(intersect_triangle(Vec3d(s->p_light) + Vec3d(0, 0, 1), Vec3d(0, 0, -1),
                                       Vec3d(p[0]), Vec3d(p[1]), Vec3d(p[2]))
                        .has_value());
      }
    }
  }
  EXPECT_EQ(seen.size(), lights.area_light_count());
  EXPECT_EQ(lights.area_light_count(), 4u);
  EXPECT_EQ(*seen.rbegin(), 3);
  // Out of range.
  EXPECT_EQ(lights.area_light_index(0, 4), -1);
  EXPECT_EQ(lights.area_light_index(9, 0), -1);
}

TEST(LightSet, OneSidedBackFacesGiveNothing) {
  Scene scene;
  add_emitter(scene, make_quad({0, 0, 0}, {0, 0, 1}, {1, 1}), Rgb(1.f), false);
  add_emitter(scene, make_quad({0, 0, 5}, {0, 0, 1}, {1, 1}), Rgb(1.f), true);
  LightSet lights(scene);
  const LightSampleContext below{Vec3f(0.1f, 0.2f, -1)}, in_plane{Vec3f(3, 0, 0)};
  Pcg32 rng(1, 2);
  for (int i = 0; i < 200; ++i) {
    const Vec2f u = next_2d(rng);
    EXPECT_FALSE(lights.sample_li(0, below, u).has_value());
    EXPECT_FALSE(lights.sample_li(0, in_plane, u).has_value());
    // The two-sided one is seen from behind from z = 4.
    auto s = lights.sample_li(2, {Vec3f(0.1f, 0.2f, 4)}, u);
    ASSERT_TRUE(s.has_value());
    EXPECT_EQ(s->L, Rgb(1.f));
    EXPECT_EQ(s->n_light, Vec3f(0, 0, 1));
  }
  EXPECT_EQ(lights.pdf_li(0, below, {0, 0, 1}, {0.1f, 0.2f, 0}, {0, 0, 1}), 0.f);
  EXPECT_GT(lights.pdf_li(0, {Vec3f(0.1f, 0.2f, 1)}, {0, 0, -1}, {0.1f, 0.2f, 0}, {0, 0, 1}), 0.f);
  EXPECT_EQ(lights.area_radiance(0, {0, 0, 1}, {0.5f, 0.5f}, {0, 0, -1}), Rgb(0.f));
  EXPECT_EQ(lights.area_radiance(0, {0, 0, 1}, {0.5f, 0.5f}, normalize(Vec3f(1, 0, 1))), Rgb(1.f));
  EXPECT_EQ(lights.area_radiance(2, {0, 0, 1}, {0.5f, 0.5f}, {0, 0, -1}), Rgb(1.f));
}

TEST(LightSet, FrontFacesAgreeWithEmbreeHitNormals) {
  // One-sided icospheres: baked (placed once) and instanced (placed twice), one of each
  // mirrored. The emitting side must be the side Hit::normal points to.
  Scene scene;
  add_emitter(scene, make_icosphere({0, 0, 0}, 1, 1), Rgb(1.f), false,
              Transform::translate({-4, 0, 0}) * Transform::scale(Vec3f(1, -1, 1)));
  add_emitter(scene, make_icosphere({0, 0, 0}, 1, 1), Rgb(1.f), false,
              Transform::translate({4, 0, 0}));
  Instance twin = scene.instances[1];
  twin.world_from_object = Transform::translate({0, 4, 0}) * Transform::scale(Vec3f(-1, 1, 1));
  scene.instances.push_back(twin);
  LightSet lights(scene);
  EmbreeScene accel(scene);
  int checked = 0;
  for (uint32_t i = 0; i < scene.instances.size(); ++i)
    for (uint32_t t = 0; t < 80; ++t) {
      const auto p = world_triangle(scene, i, t);
      const Vec3f centroid = (p[0] + p[1] + p[2]) / 3.f;
      const Vec3f center = scene.instances[i].world_from_object.point({0, 0, 0});
      // From outside the sphere, towards the triangle's centroid.
      const Vec3f origin = center + (centroid - center) * 3.f;
      const auto hit = accel.intersect({origin, centroid - origin});
      ASSERT_TRUE(hit.has_value());
      const int64_t l = lights.area_light_index(hit->instance, hit->triangle);
      ASSERT_GE(l, 0);
      const auto s = lights.sample_li(static_cast<size_t>(l), {origin}, {0.3f, 0.6f});
      ASSERT_TRUE(s.has_value()) << "seen from outside, the outward front must emit";
      expect_near(s->n_light, hit->normal, 1e-5f);
      EXPECT_GT(dot(hit->normal, centroid - center), 0) << "outward";
      // And from inside, nothing.
      EXPECT_FALSE(lights.sample_li(static_cast<size_t>(l), {center}, {0.3f, 0.6f}).has_value());
      ++checked;
    }
  EXPECT_EQ(checked, 240);
}

// --- Errors, counters, lifetime ------------------------------------------------------------------

TEST(LightSet, RejectsUnusableLightData) {
  auto with_light = [](Light l) {
    Scene s;
    s.source = "scene.yaml";
    s.lights.push_back(l);
    return s;
  };
  Light bad;
  bad.intensity = Rgb(-1.f);
  NR_EXPECT_THROW_MSG(LightSet{with_light(bad)}, InputError, "negative or not finite");
  bad = Light();
  bad.position = Vec3f(std::nanf(""));
  NR_EXPECT_THROW_MSG(LightSet{with_light(bad)}, InputError, "position");
  bad = Light();
  bad.type = Light::Type::Spot;
  bad.inner_cone_deg = 40;
  bad.outer_cone_deg = 30;
  NR_EXPECT_THROW_MSG(LightSet{with_light(bad)}, InputError, "inner <= outer");
  bad = Light();
  bad.type = Light::Type::Directional;
  bad.direction = Vec3f(0.f);
  NR_EXPECT_THROW_MSG(LightSet{with_light(bad)}, InputError, "direction");

  Scene emissive;
  add_emitter(emissive, make_quad({0, 0, 0}, {0, 0, 1}, {1, 1}), Rgb(1, -1, 1), false);
  NR_EXPECT_THROW_MSG(LightSet{emissive}, InputError, "emission");

  Scene env;
  env.environment.type = Environment::Type::Image;
  env.environment.file = "sky.exr";
  env.environment.radiance = Rgb(1.f);
  env.environment.image = std::make_shared<Image>(4, 2, 3, 1.f);
  env.environment.world_from_env = Transform::scale(2);
  NR_EXPECT_THROW_MSG(LightSet{env}, InputError, "not a rotation");
  auto nan_map = std::make_shared<Image>(4, 2, 3, 1.f);
  nan_map->at(1, 1, 2) = std::nanf("");
  env.environment.image = nan_map;
  env.environment.world_from_env = Transform();
  NR_EXPECT_THROW_MSG(LightSet{env}, InputError, "sky.exr");
}

TEST(LightSet, CountsSamplesInBatches) {
  Scene scene;
  add_emitter(scene, make_quad({0, 0, 0}, {0, 0, 1}, {1, 1}), Rgb(1.f), false);
  LightSet lights(scene);
  LightSet::flush_thread_counters();
  const int64_t samples = counter("lights.samples").value();
  const int64_t rejected = counter("lights.samples_rejected").value();
  const int64_t nans = counter("lights.nans_caught").value();
  for (int i = 0; i < 1000; ++i) {
    const Vec2f u((i + 0.5f) / 1000, 0.5f);
    (void)lights.sample_li(0, {Vec3f(0, 0, 1)}, u);
    (void)lights.sample_li(0, {Vec3f(0, 0, -1)}, u);  // behind: rejected
  }
  // A NaN shading point gives no sample (it is not counted as a NaN the lights made: the
  // area light's distance test rejects it first).
  EXPECT_FALSE(lights.sample_li(0, {Vec3f(std::nanf(""))}, {0.5f, 0.5f}).has_value());
  // Counts are buffered per thread until 256 accumulate or a flush.
  LightSet::flush_thread_counters();
  EXPECT_EQ(counter("lights.samples").value() - samples, 2001);
  EXPECT_EQ(counter("lights.samples_rejected").value() - rejected, 1001);
  EXPECT_EQ(counter("lights.nans_caught").value() - nans, 0);
}

uint32_t bits(float v) {
  return std::bit_cast<uint32_t>(v);
}

/// choose_and_sample() against choose() then sample_li() on each entry: the same light, pmf
/// and sample to the bit (its vector lanes repeat the scalar arithmetic), inactive entries
/// untouched, and count_choice() counting what sample_li() counted.
void expect_choose_and_sample_is_scalar(const Scene& scene, std::vector<LightSampleContext> ctx,
                                        uint64_t seed) {
  LightSet lights(scene);
  Pcg32 rng(seed, 1);
  const size_t n = ctx.size();
  std::vector<float> u_light(n), ux(n), uy(n);
  std::vector<uint8_t> active(n);
  for (size_t i = 0; i < n; ++i) {
    u_light[i] = rng.next_float();
    ux[i] = rng.next_float();
    uy[i] = rng.next_float();
    active[i] = rng.next_float() < 0.85f;
  }
  // Corners of the unit square among the draws (the triangle map's edges and vertices).
  for (size_t i = 0; i < std::min<size_t>(n, 8); ++i) {
    ux[i] = (i & 1) ? 0.f : 0.99999994f;
    uy[i] = (i & 2) ? 0.f : ux[i];
  }
  std::vector<LightChoice> out(n);
  for (LightChoice& c : out) c.light = 12345;  // stays on inactive entries
  LightSet::flush_thread_counters();
  const int64_t samples0 = counter("lights.samples").value();
  const int64_t rejected0 = counter("lights.samples_rejected").value();
  const int64_t nans0 = counter("lights.nans_caught").value();
  lights.choose_and_sample(n, ctx.data(), u_light.data(), ux.data(), uy.data(), active.data(),
                           out.data());
  for (const LightChoice& c : out)
    if (c.light != 12345) LightSet::count_choice(c);
  LightSet::flush_thread_counters();
  const int64_t samples1 = counter("lights.samples").value();
  const int64_t rejected1 = counter("lights.samples_rejected").value();
  const int64_t nans1 = counter("lights.nans_caught").value();

  int sampled = 0;
  for (size_t i = 0; i < n; ++i) {
    SCOPED_TRACE(format("entry {}: p {}, u {} ({}, {})", i, ctx[i].p, u_light[i], ux[i], uy[i]));
    const LightChoice& c = out[i];
    if (!active[i]) {
      EXPECT_EQ(c.light, 12345);
      continue;
    }
    const auto chosen = lights.choose(u_light[i]);
    ASSERT_EQ(c.light >= 0, chosen.has_value());
    if (!chosen) continue;
    EXPECT_EQ(static_cast<size_t>(c.light), chosen->first);
    EXPECT_EQ(bits(c.pmf), bits(chosen->second));
    const auto s = lights.sample_li(chosen->first, ctx[i], {ux[i], uy[i]});
    ASSERT_EQ(c.sample.has_value(), s.has_value());
    if (!s) continue;
    ++sampled;
    for (int k = 0; k < 3; ++k) {
      EXPECT_EQ(bits(c.sample->L[k]), bits(s->L[k])) << "L " << k;
      EXPECT_EQ(bits(c.sample->wi[k]), bits(s->wi[k])) << "wi " << k;
      EXPECT_EQ(bits(c.sample->p_light[k]), bits(s->p_light[k])) << "p_light " << k;
      EXPECT_EQ(bits(c.sample->n_light[k]), bits(s->n_light[k])) << "n_light " << k;
    }
    EXPECT_EQ(bits(c.sample->pdf), bits(s->pdf));
    EXPECT_EQ(bits(c.sample->distance), bits(s->distance));
    EXPECT_EQ(c.sample->delta, s->delta);
  }
  if (!lights.empty()) {
    EXPECT_GT(sampled, static_cast<int>(n) / 4);
  }
  // The scalar calls above counted what count_choice() counted.
  LightSet::flush_thread_counters();
  EXPECT_EQ(counter("lights.samples").value() - samples1, samples1 - samples0);
  EXPECT_EQ(counter("lights.samples_rejected").value() - rejected1, rejected1 - rejected0);
  EXPECT_EQ(counter("lights.nans_caught").value() - nans1, nans1 - nans0);
}

TEST(LightSet, ChooseAndSampleIsChooseThenSampleLiBitForBit) {
  // Every kind of light (textured and punctual ones go to the scalar code, mixed with the
  // vector lanes), and many small triangles of an emissive sphere, seen from random points,
  // from points on the lights' planes and corners, at distances that take the double-precision
  // path (tiny and huge), and from a NaN point; entry counts that are no multiple of 8.
  Scene kinds = all_kinds_scene();
  Scene sphere;
  add_emitter(sphere, make_icosphere({0.5f, -0.25f, 1}, 0.75f, 2), Rgb(0.5f, 1, 2), false);
  add_emitter(sphere, make_quad({0, 0, -3}, {0, 0, 1}, {2, 2}), Rgb(3.f), true);
  Pcg32 rng(7, 1);
  auto random_points = [&](size_t n, float extent) {
    std::vector<LightSampleContext> ctx(n);
    for (auto& c : ctx)
      c.p = Vec3f(rng.next_float() - 0.5f, rng.next_float() - 0.5f, rng.next_float() - 0.5f) *
            (2 * extent);
    return ctx;
  };
  for (const Scene* scene : {&kinds, &sphere}) {
    std::vector<LightSampleContext> ctx = random_points(203, 5.f);
    ctx[8].p = {0.25f, 0.2f, 2};          // on the one-sided quad's plane
    ctx[9].p = {0.f, 0.f, 2};             // its centre
    ctx[10].p = {3, 0, 0};                // a corner of the two-sided triangle
    ctx[11].p = {3.5f, 0.5f, 1e-17f};     // just above that triangle: a tiny distance
    ctx[12].p = {1e18f, -2e18f, 3e17f};   // a huge distance
    ctx[13].p = Vec3f(std::nanf(""));
    ctx[14].p = {0.5f, -0.25f, 1.75f};    // on the sphere's top
    expect_choose_and_sample_is_scalar(*scene, ctx, 11);
    expect_choose_and_sample_is_scalar(*scene, random_points(5, 1.f), 12);
  }
  // No light at all: nothing is chosen.
  expect_choose_and_sample_is_scalar(Scene{}, random_points(9, 1.f), 13);
}

TEST(LightSet, OutlivesItsSceneAndMoves) {
  std::optional<LightSet> lights;
  {
    Scene scene = all_kinds_scene();
    lights.emplace(scene);
  }
  LightSet moved = std::move(*lights);
  // The textured quad (lights 3, 4) still reads its texture: 1 x 3 x 0.5.
  auto s = moved.sample_li(3, {Vec3f(0, 0.1f, 0.2f)}, {0.4f, 0.4f});
  ASSERT_TRUE(s.has_value());
  expect_near(s->L, Rgb(1.5f), 1e-6f);
  EXPECT_EQ(moved.area_radiance(4, {1, 0, 0}, {0.2f, 0.7f}, {1, 0, 0}), Rgb(1.5f));
}

}  // namespace
}  // namespace nrlab::testing
