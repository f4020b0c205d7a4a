// nrlab-test-labels: unit
// Exact (non-statistical) answers of each light kind: point, spot (falloff and its power
// integral) and directional values; textured area emission at the sample's UV (set 0, set 1,
// no UVs) and its power floor; the environment map's direction mapping, rotation, zero pdf
// on black texels and agreement of sample_li with environment_radiance/environment_pdf; and
// that no light produces a NaN from degenerate shading points or extreme sample values.
#include <cmath>

#include "core/lights/light.h"
#include "core/scene/primitives.h"
#include "core/scene/texture_eval.h"
#include "tests/core/lights/light_test_util.h"
#include "tests/testing/testing.h"

namespace nrlab::testing {
namespace {

// --- Delta lights ----------------------------------------------------------------------------

TEST(LightKinds, PointLightIsIntensityOverDistanceSquared) {
  Scene scene;
  Light l;
  l.type = Light::Type::Point;
  l.position = {1, 2, 3};
  l.intensity = Rgb(4, 5, 6);
  scene.lights.push_back(l);
  LightSet lights(scene);
  auto s = lights.sample_li(0, {Vec3f(1, 2, 1)}, {0.1f, 0.9f});
  ASSERT_TRUE(s.has_value());
  expect_near(s->L, Rgb(1, 1.25f, 1.5f));
  expect_near(s->wi, {0, 0, 1});
  EXPECT_EQ(s->pdf, 1.f);
  EXPECT_TRUE(s->delta);
  EXPECT_EQ(s->p_light, l.position);
  EXPECT_FLOAT_EQ(s->distance, 2.f);
  EXPECT_EQ(lights.pdf_li(0, {Vec3f(0.f)}, {0, 0, 1}, l.position, {0, 0, 1}), 0.f);
  // At the light itself there is no direction.
  EXPECT_FALSE(lights.sample_li(0, {l.position}, {0.5f, 0.5f}).has_value());
}

TEST(LightKinds, SpotFalloffIsSmoothstepInCosineAndPowerIsItsIntegral) {
  Scene scene;
  Light l;
  l.type = Light::Type::Spot;
  l.position = {0, 0, 0};
  l.direction = {0, 0, -1};
  l.intensity = Rgb(2.f);
  l.inner_cone_deg = 15;
  l.outer_cone_deg = 40;
  scene.lights.push_back(l);
  LightSet lights(scene);
  const double ci = std::cos(15 * kPiD / 180), co = std::cos(40 * kPiD / 180);
  auto falloff = [&](double theta) {
    const double c = std::cos(theta);
    if (c >= ci) return 1.0;
    if (c < co) return 0.0;
    const double t = (c - co) / (ci - co);
    return t * t * (3 - 2 * t);
  };
  // Points at distance 2 below the light at angles across the cone's edge.
  for (double deg : {0.0, 10.0, 15.0, 20.0, 27.5, 35.0, 39.0, 41.0, 90.0, 150.0}) {
    const double th = deg * kPiD / 180;
    const Vec3f p(Vec3d(2 * std::sin(th), 0, -2 * std::cos(th)));
    auto s = lights.sample_li(0, {p}, {0.5f, 0.5f});
    const double expected = 2 * falloff(th) / 4;
    if (expected == 0) {
      EXPECT_FALSE(s.has_value()) << deg;
      continue;
    }
    ASSERT_TRUE(s.has_value()) << deg;
    EXPECT_NEAR(s->L.x, expected, 2e-6) << deg;
  }
  // Power = integral of I falloff over the sphere (midpoint rule in theta, error ~1e-9).
  double integral = 0;
  const int n = 200000;
  for (int i = 0; i < n; ++i) {
    const double th = (i + 0.5) * kPiD / n;
    integral += 2 * falloff(th) * 2 * kPiD * std::sin(th) * kPiD / n;
  }
  EXPECT_NEAR(lights.power(0).x, integral, 1e-5 * integral);
}

TEST(LightKinds, DirectionalLightGivesItsIrradiance) {
  Scene scene;
  add_emitter(scene, make_quad({0, 0, 0}, {0, 0, 1}, {2, 2}), Rgb(0.f), false);
  scene.materials[0].emission = Rgb(0.f);  // geometry only, for the bounding sphere
  Light l;
  l.type = Light::Type::Directional;
  l.direction = normalize(Vec3f(1, 0, -1));
  l.intensity = Rgb(3.f);
  scene.lights.push_back(l);
  LightSet lights(scene);
  ASSERT_EQ(lights.size(), 1u);
  const LightSampleContext ctx{Vec3f(0.5f, 0.5f, 0)};
  auto s = lights.sample_li(0, ctx, {0.2f, 0.2f});
  ASSERT_TRUE(s.has_value());
  expect_near(s->wi, -l.direction);
  EXPECT_EQ(s->L, Rgb(3.f));
  EXPECT_TRUE(s->delta);
  EXPECT_EQ(s->distance, kInfinity);
  // p_light is outside the scene's bounding sphere (radius sqrt(2), centred at 0).
  EXPECT_GT(length(s->p_light), std::sqrt(2.f));
  // Irradiance on the plane z = 0: E cos(45 degrees).
  EXPECT_NEAR(s->L.x * dot(s->wi, Vec3f(0, 0, 1)), 3 / std::sqrt(2.f), 1e-5);
  EXPECT_NEAR(lights.power(0).x, kPi * 2 * 3, 1e-4);  // pi r^2 E, r^2 = 2
}

// --- Textured area lights ----------------------------------------------------------------------

/// A 4 x 3 bilinear texture of distinct values.
Texture ramp_texture() {
  auto img = std::make_shared<Image>(4, 3, 3);
  for (int y = 0; y < 3; ++y)
    for (int x = 0; x < 4; ++x) img->set_rgb(x, y, Rgb(1.f + x, 1.f + 2 * y, 0.5f + x * y));
  Texture t;
  t.name = "ramp";
  t.image = img;
  t.wrap_u = t.wrap_v = TextureWrap::Clamp;
  return t;
}

/// Barycentrics (b1, b2) of p in triangle corners.
Vec2d barycentrics(const std::array<Vec3f, 3>& c, const Vec3f& p) {
  const Vec3d e1 = Vec3d(c[1] - c[0]), e2 = Vec3d(c[2] - c[0]), r = Vec3d(p - c[0]);
  const double d11 = dot(e1, e1), d12 = dot(e1, e2), d22 = dot(e2, e2);
  const double r1 = dot(r, e1), r2 = dot(r, e2), det = d11 * d22 - d12 * d12;
  return {(d22 * r1 - d12 * r2) / det, (d11 * r2 - d12 * r1) / det};
}

/// A textured quad with UV sets 0 and 1 (set 1 a different affine image of set 0).
Scene textured_quad_scene(int uv_set, bool with_uvs) {
  Scene scene;
  scene.textures.push_back(ramp_texture());
  Mesh quad = make_quad({0, 0, 0}, {0, 0, 1}, {1.f, 0.6f});
  for (const Vec2f& uv : quad.uvs) quad.uvs1.push_back({0.2f + 0.5f * uv.y, 0.9f - 0.7f * uv.x});
  if (!with_uvs) {
    quad.uvs.clear();
    quad.uvs1.clear();
  }
  add_emitter(scene, quad, Rgb(0.5f, 1, 2), false, Transform::rotate(30, {1, 1, 0}));
  scene.materials[0].emission_texture.texture = 0;
  scene.materials[0].emission_texture.uv_set = uv_set;
  scene.materials[0].emission_strength = 2;
  return scene;
}

void check_emission_at_sample_uv(int uv_set, bool with_uvs) {
  const Scene scene = textured_quad_scene(uv_set, with_uvs);
  LightSet lights(scene);
  const Mesh& mesh = scene.meshes[0];
  const Vec3f n = normalize(scene.instances[0].world_from_object.normal({0, 0, 1}));
  const LightSampleContext ctx{n * 0.8f + Vec3f(0.1f, 0, 0)};
  Pcg32 rng(3, 4);
  for (int i = 0; i < 200; ++i) {
    const size_t l = i % 2;
    auto s = lights.sample_li(l, ctx, next_2d(rng));
    ASSERT_TRUE(s.has_value());
    // The texture's UV at the sampled point, from its barycentrics in the world triangle.
    const Vec3u& t = mesh.triangles[l];
    const Vec2d b = barycentrics(world_triangle(scene, 0, static_cast<uint32_t>(l)), s->p_light);
    const float b1 = float(b.x), b2 = float(b.y), b0 = 1 - b1 - b2;
    auto interp = [&](const std::vector<Vec2f>& uv) {
      return uv[t.x] * b0 + uv[t.y] * b1 + uv[t.z] * b2;
    };
    const Vec2f hit_uv = with_uvs ? interp(mesh.uvs) : Vec2f(b1, b2);
    const Vec2f tex_uv = uv_set == 1 && with_uvs ? interp(mesh.uvs1) : hit_uv;
    const Rgb expected = eval_emission(scene, scene.materials[0], tex_uv);
    expect_near(s->L, expected, 2e-4f * max_component(expected));
    // What a BSDF-sampled hit there sees: area_radiance at SurfaceInteraction::uv.
    expect_near(lights.area_radiance(l, n, hit_uv, n), expected, 2e-4f * max_component(expected));
  }
}

TEST(LightKinds, TexturedEmissionAtTheSampleUv) {
  check_emission_at_sample_uv(0, true);
}
TEST(LightKinds, TexturedEmissionOnUvSet1) {
  check_emission_at_sample_uv(1, true);
}
TEST(LightKinds, TexturedEmissionWithoutUvsUsesBarycentrics) {
  check_emission_at_sample_uv(0, false);
}

TEST(LightKinds, TexturedPowerHasAFloor) {
  // The triangle's UVs cover only black texels; the texture's one bright texel elsewhere
  // sets the floor: pi A L (mean texel / 64).
  Scene scene;
  auto img = std::make_shared<Image>(4, 4, 3, 0.f);
  img->set_rgb(3, 3, Rgb(16.f));
  Texture t;
  t.image = img;
  t.filter = TextureFilter::Nearest;
  scene.textures.push_back(t);
  Mesh tri = triangle_mesh({0, 0, 0}, {1, 0, 0}, {0, 1, 0});
  tri.uvs = {{0.1f, 0.1f}, {0.4f, 0.1f}, {0.1f, 0.4f}};
  add_emitter(scene, tri, Rgb(2.f), false);
  scene.materials[0].emission_texture.texture = 0;
  LightSet lights(scene);
  EXPECT_NEAR(lights.power(0).x, kPi * 0.5f * 2 * (1.f / 64), 1e-6);
  EXPECT_GT(lights.choice_pmf(0), 0.f);
}

// --- Environment maps --------------------------------------------------------------------------

/// A w x h map whose texels all differ, with a black column.
std::shared_ptr<Image> labelled_map(int w, int h) {
  auto img = std::make_shared<Image>(w, h, 3);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      img->set_rgb(x, y, x == 2 ? Rgb(0.f) : Rgb(float(1 + x), float(1 + y), float(x * y)));
  return img;
}

Scene map_scene(const Transform& world_from_env) {
  Scene scene;
  scene.environment.type = Environment::Type::Image;
  scene.environment.image = labelled_map(16, 8);
  scene.environment.radiance = Rgb(2.f);
  scene.environment.world_from_env = world_from_env;
  return scene;
}

TEST(LightKinds, EnvironmentMapFollowsTheSceneConvention) {
  for (const Transform& xf : {Transform(), Transform::rotate(-65, normalize(Vec3f(1, 3, -2)))}) {
    const Scene scene = map_scene(xf);
    LightSet lights(scene);
    const Image& img = *scene.environment.image;
    // Every texel centre, mapped by the convention of core/scene/scene.h and rotated.
    for (int y = 0; y < 8; ++y)
      for (int x = 0; x < 16; ++x) {
        const Vec3f d = normalize(xf.vector(env_direction({(x + 0.5f) / 16, (y + 0.5f) / 8})));
        EXPECT_EQ(lights.environment_radiance(d), img.rgb(x, y) * 2.f) << x << " " << y;
        EXPECT_EQ(lights.environment_pdf(d) == 0, x == 2) << x << " " << y;
      }
  }
  // Landmarks without rotation: up (+y) is row 0, -z the centre column (u = 0.5), +x u = 0.75.
  const Scene scene = map_scene(Transform());
  LightSet lights(scene);
  const Image& img = *scene.environment.image;
  EXPECT_EQ(lights.environment_radiance(normalize(Vec3f(0, 1, -0.01f))), img.rgb(8, 0) * 2.f);
  EXPECT_EQ(lights.environment_radiance(normalize(Vec3f(0.01f, -0.05f, -1))), img.rgb(8, 4) * 2.f);
  EXPECT_EQ(lights.environment_radiance(normalize(Vec3f(1, 0.3f, 0.01f))), img.rgb(12, 3) * 2.f);
  // A quarter turn about +y brings -z to -x.
  const Scene turned = map_scene(Transform::rotate(90, {0, 1, 0}));
  LightSet turned_lights(turned);
  EXPECT_EQ(turned_lights.environment_radiance(normalize(Vec3f(-1, -0.05f, -0.01f))),
            img.rgb(8, 4) * 2.f);
}

TEST(LightKinds, EnvironmentSamplesAgreeWithRadianceAndPdf) {
  const Scene scene = map_scene(Transform::rotate(33, {0.2f, 1, 0.4f}));
  LightSet lights(scene);
  Pcg32 rng(5, 6);
  for (int i = 0; i < 2000; ++i) {
    auto s = lights.sample_li(0, {Vec3f(1, 2, 3)}, next_2d(rng));
    ASSERT_TRUE(s.has_value());
    // Bit for bit: MIS weights of light and BSDF samples then see the same densities.
    EXPECT_EQ(s->L, lights.environment_radiance(s->wi));
    EXPECT_EQ(s->pdf, lights.environment_pdf(s->wi));
    EXPECT_EQ(s->pdf, lights.pdf_li(0, {Vec3f(0.f)}, s->wi, Vec3f(0.f), Vec3f(0.f)));
    EXPECT_GT(max_component(s->L), 0.f);
    EXPECT_EQ(s->distance, kInfinity);
  }
  // The pdf integrates to 1: it is constant per texel, so a sum over texel centres times
  // their solid angles is exact.
  const Image& img = *scene.environment.image;
  double total = 0;
  for (int y = 0; y < img.height(); ++y)
    for (int x = 0; x < img.width(); ++x) {
      const Vec3f d = normalize(scene.environment.world_from_env.vector(
          env_direction({(x + 0.5f) / img.width(), (y + 0.5f) / img.height()})));
      const double omega =
          2 * kPiD / img.width() *
          (std::cos(kPiD * y / img.height()) - std::cos(kPiD * (y + 1) / img.height()));
      total += lights.environment_pdf(d) * omega;
    }
  EXPECT_NEAR(total, 1.0, 1e-5);
}

TEST(LightKinds, EnvironmentPowerUsesTheSolidAngleMean) {
  // A constant map's solid-angle mean is the constant (the texel solid angles sum to 4 pi).
  Scene scene;
  add_emitter(scene, make_quad({0, 0, 0}, {0, 0, 1}, {2, 2}), Rgb(0.f), false);
  scene.materials[0].emission = Rgb(0.f);
  scene.environment.type = Environment::Type::Image;
  scene.environment.image = std::make_shared<Image>(7, 5, 3, 0.25f);
  scene.environment.radiance = Rgb(2.f);
  LightSet lights(scene);
  EXPECT_NEAR(lights.power(0).x, kPi * 2 * 4 * kPi * 0.5f, 1e-4);  // pi r^2 4 pi <L>
}

// --- No NaN, ever --------------------------------------------------------------------------------

TEST(LightKinds, NoLightProducesANaN) {
  Scene scene;
  add_emitter(scene, make_quad({0, 0, 0}, {0, 0, 1}, {1, 1}), Rgb(1.f), true);
  add_emitter(scene, triangle_mesh({1e-6f, 0, 5}, {2e-6f, 0, 5}, {1e-6f, 1e-6f, 5}), Rgb(1.f),
              true);
  add_emitter(scene, triangle_mesh({-1e17f, -1e17f, 9}, {1e17f, -1e17f, 9}, {0, 1e17f, 9}),
              Rgb(1.f), false);
  Light point, spot, sun;
  point.type = Light::Type::Point;
  spot.type = Light::Type::Spot;
  spot.inner_cone_deg = spot.outer_cone_deg = 20;  // a hard edge
  sun.type = Light::Type::Directional;
  scene.lights = {point, spot, sun};
  scene.environment.type = Environment::Type::Image;
  scene.environment.image = labelled_map(5, 3);
  scene.environment.radiance = Rgb(1.f);
  LightSet lights(scene);
  const float nan = std::nanf(""), big = 3e38f;
  const std::vector<Vec3f> points = {
      {0, 0, 0}, {0.5f, 0.5f, 0}, {-0.5f, -0.5f, 0}, {3, 0, 0},   {1e-6f, 0, 5},
      {0, 0, 5}, {0, 0, 1e-30f},  {0, 0, -1e-30f},   {big, 0, 1}, {0, -big, -big},
      {1, 1, 9}, Vec3f(nan),      {0, 0, kInfinity}};
  const std::vector<Vec2f> us = {{0, 0},
                                 {0, kOneMinusEpsilon},
                                 {kOneMinusEpsilon, 0},
                                 {kOneMinusEpsilon, kOneMinusEpsilon},
                                 {0.5f, 0.5f},
                                 {1e-7f, 0.3f}};
  for (size_t l = 0; l < lights.size(); ++l)
    for (const Vec3f& p : points)
      for (const Vec2f& u : us) {
        auto s = lights.sample_li(l, {p, Vec3f(0, 0, 1)}, u);
        if (!s) continue;
        EXPECT_TRUE(is_finite(s->L) && std::isfinite(s->pdf) && s->pdf > 0)
            << "light " << l << " at " << p << " u " << u;
        EXPECT_NEAR(length(s->wi), 1.f, 1e-5f) << "light " << l << " at " << p;
        EXPECT_TRUE(s->distance > 0 && is_finite(s->p_light)) << "light " << l << " at " << p;
        const float pdf = lights.pdf_li(l, {p}, s->wi, s->p_light, s->n_light);
        EXPECT_TRUE(std::isfinite(pdf) && pdf >= 0) << "light " << l << " at " << p;
      }
  for (const Vec3f& d : {Vec3f(0, 1, 0), Vec3f(0, -1, 0), Vec3f(0, 0, 1), Vec3f(0, 0, -1)}) {
    EXPECT_TRUE(std::isfinite(lights.environment_pdf(d)));
    EXPECT_TRUE(is_finite(lights.environment_radiance(d)));
  }
}

}  // namespace
}  // namespace nrlab::testing
