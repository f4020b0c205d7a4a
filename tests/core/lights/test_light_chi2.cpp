// nrlab-test-labels: statistical
// Chi-square goodness of fit of LightSet::sample_li() directions against pdf_li() and
// environment_pdf() (tests/testing/chi2.h), 10^6 samples each: a triangle seen from several
// points (grazing, oblique, from behind a two-sided one), a mesh light with the light choice
// inside (a bumpy one-sided grid under a mirroring, non-uniform transform, and a two-sided
// quad of another radiance), the constant environment and environment maps with a sun-like
// spot, a rotation, black texels and a sun at the pole.
//
// Fixed seeds make the outcome deterministic; with fresh seeds, correct code would fail this
// file with probability 0.01 (Sidak-corrected over its kTests tests; 12 fresh seeds per test
// gave uniform p-values). The expected counts come from the midpoint rule with quadrature^2
// points per bin. Light supports and texel edges cut bins, so the quadrature is chosen per
// test such that its error adds less than ~3 to the statistic (measured against 4x finer
// quadrature), well below the statistic's spread sqrt(2 dof); where no affordable quadrature
// does (a grazing sliver, tiny bright texels at a pole), the test bins in coordinates that
// fit the support (stated there).
#include <cmath>

#include "core/accel/triangle_geometry.h"
#include "core/lights/light.h"
#include "core/scene/primitives.h"
#include "tests/core/lights/light_test_util.h"
#include "tests/testing/chi2.h"
#include "tests/testing/testing.h"

namespace nrlab::testing {
namespace {

constexpr int kTests = 10;

Chi2Options options(uint64_t seed, int quadrature = 64) {
  Chi2Options o;
  o.seed = seed;
  o.test_count = kTests;
  o.quadrature = quadrature;
  return o;
}

/// Chi-square test of "choose a light by power, then sample_li()" from ctx against
/// area_lights_pdf() or, when there is no area light, environment_pdf().
Chi2Result test_light_set(const Scene& scene, const LightSet& lights, const LightSampleContext& ctx,
                          const Chi2Options& o) {
  return chi2_test_directions(
      [&](Pcg32& rng) -> std::optional<Vec3f> {
        auto choice = lights.choose(rng.next_float());
        if (!choice) return std::nullopt;
        auto s = lights.sample_li(choice->first, ctx, next_2d(rng));
        if (!s) return std::nullopt;
        return s->wi;
      },
      [&](const Vec3f& w) -> double {
        if (lights.area_light_count() > 0) return area_lights_pdf(scene, lights, ctx, w);
        return lights.environment_pdf(w);
      },
      o);
}

void expect_passes(const Chi2Result& r, const char* what, double success_fraction = 1) {
  EXPECT_TRUE(r.passed) << what << ": " << r.message;
  // The successful fraction of the samples integrates the pdf (the quadrature's error, set
  // by cut bins as above, is below 1e-3); rejected samples are exactly the rest.
  EXPECT_NEAR(r.pdf_integral, success_fraction, 2e-3) << what;
  EXPECT_NEAR(r.pdf_integral + double(r.failed_samples) / 1e6, 1.0, 2e-3) << what;
}

// --- One triangle ----------------------------------------------------------------------------

/// A triangle in the plane x = 1 facing +x, wide enough to span many bins from nearby.
Scene triangle_scene(bool double_sided) {
  Scene s;
  add_emitter(s, triangle_mesh({1, -1, -0.8f}, {1, 1.2f, -0.5f}, {1, 0.1f, 1.1f}), Rgb(1.f),
              double_sided);
  return s;
}

TEST(LightChi2, TriangleNearby) {
  Scene scene = triangle_scene(false);
  LightSet lights(scene);
  expect_passes(test_light_set(scene, lights, {Vec3f(1.5f, 0, 0)}, options(1, 128)), "nearby");
}

TEST(LightChi2, TriangleGrazing) {
  // Just in front of the plane and beside the triangle: a sliver 0.3-0.8 degrees above the
  // horizon, where |cos theta_light| is small and d^2 / |cos| large. No quadrature resolves
  // it in (theta, phi) bins, so the directions are binned in (phi, s) around the light's
  // normal n, s = -dot(w, n) the sine of the elevation below p's plane: the solid angle is
  // ds dphi, so the density per unit (phi, s) is the solid-angle pdf itself, and the sliver
  // fills the domain.
  Scene scene = triangle_scene(false);
  LightSet lights(scene);
  const LightSampleContext ctx{Vec3f(1.03f, 2.4f, 0.3f)};
  const Vec3d n(1, 0, 0), t1(0, -1, 0), t2(0, 0, 1);
  const auto tri = world_triangle(scene, 0, 0);
  // The domain: phi over the corners (the triangle does not contain p's foot, so they bound
  // it) and s up to the closest point of the triangle, each widened a little.
  double phi0 = kInfinity, phi1 = -kInfinity;
  for (const Vec3f& c : tri) {
    const Vec3d r = Vec3d(c) - Vec3d(ctx.p);
    const double phi = std::atan2(dot(r, t2), dot(r, t1));
    phi0 = std::min(phi0, phi);
    phi1 = std::max(phi1, phi);
  }
  const Vec3d closest =
      closest_point_on_triangle(Vec3d(ctx.p), Vec3d(tri[0]), Vec3d(tri[1]), Vec3d(tri[2])).point;
  const double s_max = (ctx.p.x - 1.0) / length(closest - Vec3d(ctx.p));
  const Chi2Domain2D domain{phi0 - 0.01, phi1 + 0.01, 0, 1.01 * s_max};
  Chi2Options o = options(2, 64);
  o.bins_x = 24;
  o.bins_y = 17;
  const Chi2Result r = chi2_test_2d(
      [&](Pcg32& rng) -> std::optional<Vec2f> {
        auto s = lights.sample_li(0, ctx, next_2d(rng));
        if (!s) return std::nullopt;
        const Vec3d w(s->wi);
        return Vec2f(static_cast<float>(std::atan2(dot(w, t2), dot(w, t1))),
                     static_cast<float>(-dot(w, n)));
      },
      [&](Vec2f q) -> double {
        const double sn = q.y, cs = std::sqrt(1 - sn * sn);
        const Vec3d w = n * -sn + (t1 * std::cos(double(q.x)) + t2 * std::sin(double(q.x))) * cs;
        return area_lights_pdf(scene, lights, ctx, Vec3f(w));
      },
      domain, o);
  expect_passes(r, "grazing");
}

TEST(LightChi2, TriangleOblique) {
  Scene scene = triangle_scene(false);
  LightSet lights(scene);
  expect_passes(test_light_set(scene, lights, {Vec3f(2.2f, -1.5f, 1.2f)}, options(3, 128)),
                "oblique");
}

TEST(LightChi2, TwoSidedTriangleFromBehind) {
  Scene scene = triangle_scene(true);
  LightSet lights(scene);
  expect_passes(test_light_set(scene, lights, {Vec3f(0.4f, 0.2f, -0.1f)}, options(4, 128)),
                "two-sided from behind");
}

// --- A mesh light ----------------------------------------------------------------------------

/// A bumpy 6 x 6 grid over [0, 2]^2 with unequal cells (72 triangles of unequal areas and
/// normals), facing +z.
Mesh bumpy_grid() {
  const float xs[] = {0, 0.25f, 0.6f, 0.8f, 1.3f, 1.6f, 2};
  const float ys[] = {0, 0.4f, 0.5f, 0.9f, 1.4f, 1.5f, 2};
  Mesh m;
  m.name = "bumpy grid";
  for (float y : ys)
    for (float x : xs) m.positions.push_back({x, y, 0.06f * std::sin(3 * x) * std::cos(4 * y)});
  for (uint32_t j = 0; j < 6; ++j)
    for (uint32_t i = 0; i < 6; ++i) {
      const uint32_t a = j * 7 + i, b = a + 1, c = a + 8, d = a + 7;
      m.triangles.push_back({a, b, c});
      m.triangles.push_back({a, c, d});
    }
  return m;
}

TEST(LightChi2, MeshLightWithChoice) {
  // The bumpy grid under a mirroring, non-uniform, rotated transform, one-sided, seen from
  // the front; a two-sided quad of another radiance competes for the choice.
  Scene scene;
  const Transform grid_xf = Transform::rotate(20, {1, 0, 0.3f}) *
                            Transform::scale(Vec3f(1.2f, -0.9f, 1.f)) *
                            Transform::translate({-1, -1, 0});
  add_emitter(scene, bumpy_grid(), Rgb(1.f), false, grid_xf);
  // (Where it is, no light edge runs within half a quadrature sub-cell of a bin edge: such
  // a bin would expect 0 samples and see some.)
  add_emitter(scene, make_quad({-1.5f, 0.3f, 0.5f}, {1, 0, 0.3f}, {0.8f, 0.6f}), Rgb(4, 2, 1),
              true);
  LightSet lights(scene);
  ASSERT_EQ(lights.area_light_count(), 74u);
  expect_passes(test_light_set(scene, lights, {Vec3f(0.1f, 0.2f, 1.0f)}, options(5, 64)),
                "mesh light");
}

// --- Environments ----------------------------------------------------------------------------

TEST(LightChi2, ConstantEnvironment) {
  Scene scene;
  scene.environment.type = Environment::Type::Constant;
  scene.environment.radiance = Rgb(0.3f, 0.5f, 0.7f);
  LightSet lights(scene);
  expect_passes(
      test_light_set(scene, lights, {Vec3f(0.2f, -0.1f, 0.4f), Vec3f(0, 0, 1)}, options(6, 16)),
      "constant environment");
}

/// A 64 x 32 map with a varying sky and a bright 3 x 2 texel sun (about 70% of the power).
std::shared_ptr<Image> sun_map() {
  auto img = std::make_shared<Image>(64, 32, 3);
  for (int y = 0; y < 32; ++y)
    for (int x = 0; x < 64; ++x) {
      const float sky = 0.5f + 0.4f * std::sin(6 * kPi * (x + 0.5f) / 64) * (1 - y / 32.f);
      img->set_rgb(x, y, Rgb(sky, sky * 0.8f, sky * 1.2f));
    }
  for (int y = 10; y < 12; ++y)
    for (int x = 40; x < 43; ++x) img->set_rgb(x, y, Rgb(400, 300, 200));
  return img;
}

Scene environment_scene(std::shared_ptr<Image> img, const Transform& world_from_env) {
  Scene scene;
  scene.environment.type = Environment::Type::Image;
  scene.environment.image = std::move(img);
  scene.environment.radiance = Rgb(1.f);
  scene.environment.world_from_env = world_from_env;
  return scene;
}

TEST(LightChi2, EnvironmentMapWithSun) {
  Scene scene = environment_scene(sun_map(), Transform());
  LightSet lights(scene);
  expect_passes(test_light_set(scene, lights, {Vec3f(0.f)}, options(7)), "sun map");
}

/// The sun map with a band of black rows (pdf exactly 0 there: a sample there fails the
/// zero-cell check), optionally with a second sun in the two rows at the zenith.
std::shared_ptr<Image> banded_map(bool polar_sun) {
  auto img = sun_map();
  for (int y = 20; y < 25; ++y)
    for (int x = 0; x < 64; ++x) img->set_rgb(x, y, Rgb(0.f));
  if (polar_sun)
    for (int y = 0; y < 2; ++y)
      for (int x = 5; x < 9; ++x) img->set_rgb(x, y, Rgb(900.f));
  return img;
}

TEST(LightChi2, RotatedEnvironmentMapWithBlackBand) {
  Scene scene = environment_scene(banded_map(false), Transform::rotate(70, {1, 2, 0.5f}));
  LightSet lights(scene);
  expect_passes(test_light_set(scene, lights, {Vec3f(1, 2, 3)}, options(8, 128)), "rotated map");
}

TEST(LightChi2, EnvironmentMapPolarSunInMapCoordinates) {
  // Small bright texels cut (theta, phi) bins so that even 64^2 quadrature points miss 1% of
  // their pdf. Binned in the map's own (u, v) instead, with texel edges on bin edges, the
  // density per unit (u, v), pdf * 2 pi^2 sin(theta), is smooth within every bin and the
  // midpoint rule is accurate to ~1e-5. This tests the texel choice and the within-texel
  // warp near the pole; directions are mapped back through world_from_env.
  const Transform world_from_env = Transform::rotate(70, {1, 2, 0.5f});
  const Transform env_from_world = world_from_env.inverse();
  Scene scene = environment_scene(banded_map(true), world_from_env);
  LightSet lights(scene);
  const LightSampleContext ctx{Vec3f(1, 2, 3)};
  // Four bins per texel row resolve the within-texel warp (uniform by solid angle, not in v).
  Chi2Options o = options(9, 8);
  o.bins_x = 64;
  o.bins_y = 128;
  const Chi2Result r = chi2_test_2d(
      [&](Pcg32& rng) -> std::optional<Vec2f> {
        auto s = lights.sample_li(0, ctx, next_2d(rng));
        if (!s) return std::nullopt;
        return env_uv(env_from_world.vector(s->wi));
      },
      [&](Vec2f uv) -> double {
        const Vec3f d = normalize(world_from_env.vector(env_direction(uv)));
        return lights.environment_pdf(d) * 2 * kPiD * kPiD * std::sin(kPiD * uv.y);
      },
      {}, o);
  expect_passes(r, "polar sun in map coordinates");
}

TEST(LightChi2, EnvironmentMapOneTexelWide) {
  // The degenerate shapes: a single column (every direction of a row is one texel) and an
  // odd height; with a y-flip folded into the rotation order.
  auto img = std::make_shared<Image>(1, 7, 3);
  for (int y = 0; y < 7; ++y) img->set_rgb(0, y, Rgb(1.f + 3 * (y % 3)));
  Scene scene = environment_scene(img, Transform::rotate(-120, {0, 0, 1}));
  LightSet lights(scene);
  expect_passes(test_light_set(scene, lights, {Vec3f(0.f)}, options(10)), "one-texel-wide map");
}

}  // namespace
}  // namespace nrlab::testing
