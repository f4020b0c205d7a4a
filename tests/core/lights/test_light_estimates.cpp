// nrlab-test-labels: statistical
// Known answers estimated by light sampling ("choose a light by power, sample_li()", the
// estimator next-event estimation uses): irradiance from area lights against Lambert's exact
// polygon formula (a disk of 64 triangles on and off axis, a two-sided square from behind, a
// textured square), the constant environment's E = pi L, and an environment map's mean
// radiance and irradiance against sums over its texels.
//
// Each estimate must be within 3 standard errors (estimated from the samples, >= 2 10^5 of
// them, so the mean is normal to a good approximation) of the answer, plus 1e-5 relative for
// float round-off in the per-sample values. Fixed seeds make the outcome deterministic; with
// fresh seeds each comparison would fail correct code with probability 0.27%, and one of this
// file's 11 comparisons about 2.9% of the time.
#include <cmath>
#include <vector>

#include "core/lights/light.h"
#include "core/scene/primitives.h"
#include "tests/core/lights/light_test_util.h"
#include "tests/testing/testing.h"

namespace nrlab::testing {
namespace {

/// Relative allowance for float round-off in the per-sample values (pdf, cosines: ~1e-7).
constexpr double kRoundOff = 1e-5;

/// Per-channel estimates of the irradiance at ctx.p on a surface with unit normal n.
std::array<Estimate, 3> estimate_irradiance(const LightSet& lights, const LightSampleContext& ctx,
                                            const Vec3f& n, int64_t n_samples, uint64_t seed) {
  Pcg32 rng(seed, 0x6c69676874ull);
  std::array<Accumulator, 3> acc;
  for (int64_t i = 0; i < n_samples; ++i) {
    double f[3] = {0, 0, 0};
    const auto choice = lights.choose(rng.next_float());
    const Vec2f u = next_2d(rng);
    if (choice) {
      if (auto s = lights.sample_li(choice->first, ctx, u)) {
        const double w = std::max(0.0, double(dot(n, s->wi))) / (choice->second * s->pdf);
        for (int c = 0; c < 3; ++c) f[c] = s->L[c] * w;
      }
    }
    for (int c = 0; c < 3; ++c) acc[static_cast<size_t>(c)].add(f[c]);
  }
  return {acc[0].estimate(), acc[1].estimate(), acc[2].estimate()};
}

void expect_matches(const Estimate& e, double expected, const char* what) {
  EXPECT_NEAR(e.mean, expected, 3 * e.sigma + kRoundOff * std::abs(expected))
      << what << ": sigma " << e.sigma << ", off by " << (e.mean - expected) / e.sigma << " sigma";
  // The test must be able to fail: a standard error far below the answer.
  EXPECT_LT(e.sigma, 0.01 * std::abs(expected)) << what;
}

std::vector<Vec3d> world_corners_of_polygon(const Scene& scene, uint32_t instance,
                                            const std::vector<uint32_t>& vertices) {
  const Instance& inst = scene.instances[instance];
  const Mesh& mesh = scene.meshes[static_cast<size_t>(inst.mesh)];
  std::vector<Vec3d> out;
  for (uint32_t v : vertices) out.push_back(Vec3d(inst.world_from_object.point(mesh.positions[v])));
  return out;
}

/// The rim of make_disk(segments): vertices 1..segments in order.
std::vector<uint32_t> disk_rim(int segments) {
  std::vector<uint32_t> v;
  for (int s = 1; s <= segments; ++s) v.push_back(static_cast<uint32_t>(s));
  return v;
}

// --- The reference itself ---------------------------------------------------------------------

TEST(LightEstimates, LambertFormulaMatchesTheDiskInTheLimit) {
  // On axis at height h, a disk of radius R gives E = pi L sin^2(alpha) = pi L R^2/(R^2+h^2);
  // an inscribed n-gon differs by O(1/n^2) (2e-5 relative for n = 1024).
  const int n = 1024;
  std::vector<Vec3d> rim;
  for (int i = 0; i < n; ++i)
    rim.push_back({0.5 * std::cos(2 * kPiD * i / n), 0.5 * std::sin(2 * kPiD * i / n), 0});
  const double e = lambert_polygon_irradiance(rim, {0, 0, 1.0}, {0, 0, -1}, 2.0);
  EXPECT_NEAR(e, kPiD * 2.0 * 0.25 / 1.25, 1e-4);
}

// --- Area lights --------------------------------------------------------------------------------

TEST(LightEstimates, DiskOnAxis) {
  Scene scene;
  const Transform xf = Transform::translate({0.3f, -0.2f, 0.1f}) * Transform::rotate(25, {1, 0, 0});
  add_emitter(scene, make_disk({0, 0, 0}, {0, 0, 1}, 0.5f, 64), Rgb(2, 1, 0.5f), false, xf);
  LightSet lights(scene);
  const Vec3f axis = normalize(xf.normal({0, 0, 1}));
  const Vec3f center = xf.point({0, 0, 0});
  const LightSampleContext ctx{center + axis * 0.8f};
  const auto e = estimate_irradiance(lights, ctx, -axis, 200000, 1);
  const double ref = lambert_polygon_irradiance(world_corners_of_polygon(scene, 0, disk_rim(64)),
                                                Vec3d(ctx.p), Vec3d(-axis), 1.0);
  expect_matches(e[0], 2 * ref, "disk on axis, red");
  expect_matches(e[2], 0.5 * ref, "disk on axis, blue");
  // And the closed form of the disk itself, up to the 64-gon's 0.16% smaller area.
  EXPECT_NEAR(e[0].mean, kPiD * 2 * 0.25 / (0.25 + 0.64), 3e-3 * e[0].mean);
}

TEST(LightEstimates, DiskOffAxisTiltedReceiver) {
  Scene scene;
  add_emitter(scene, make_disk({0, 0, 0}, {0, 0, 1}, 0.5f, 64), Rgb(1.f), false);
  LightSet lights(scene);
  const LightSampleContext ctx{Vec3f(0.9f, -0.4f, 0.5f)};
  const Vec3f n = normalize(Vec3f(-0.5f, 0.5f, -1.f));
  const auto rim = world_corners_of_polygon(scene, 0, disk_rim(64));
  // Lambert's formula needs the whole light above the receiver's horizon.
  for (const Vec3d& c : rim) ASSERT_GT(dot(c - Vec3d(ctx.p), Vec3d(n)), 0);
  const auto e = estimate_irradiance(lights, ctx, n, 200000, 2);
  expect_matches(e[1], lambert_polygon_irradiance(rim, Vec3d(ctx.p), Vec3d(n), 1.0),
                 "disk off axis");
}

TEST(LightEstimates, TwoSidedSquareFromBehindWithCompetingLight) {
  // A two-sided square seen from its back, plus a point light (its E = I cos / d^2 is added
  // to the reference), so that the power-proportional light choice is part of the estimate.
  Scene scene;
  add_emitter(scene, make_quad({0, 0, 0}, {0, 0, 1}, {0.6f, 0.4f}), Rgb(3.f), true);
  Light point;
  point.type = Light::Type::Point;
  point.position = {0.5f, 0.5f, -1.f};
  point.intensity = Rgb(0.2f);
  scene.lights.push_back(point);
  LightSet lights(scene);
  const LightSampleContext ctx{Vec3f(0.2f, 0.1f, -0.5f)};
  const Vec3f n(0, 0, 1);
  const auto e = estimate_irradiance(lights, ctx, n, 400000, 3);
  const double area = lambert_polygon_irradiance(world_corners_of_polygon(scene, 0, {0, 1, 2, 3}),
                                                 Vec3d(ctx.p), Vec3d(n), 3.0);
  const Vec3d to_point = Vec3d(point.position) - Vec3d(ctx.p);
  const double point_e =
      0.2 * std::max(0.0, dot(normalize(to_point), Vec3d(n))) / length_squared(to_point);
  expect_matches(e[0], area + point_e, "two-sided square from behind plus a point light");
}

TEST(LightEstimates, TexturedSquare) {
  // A 2 x 2 texture looked up nearest: each texel covers a quarter of the square, a polygon of
  // uniform radiance, so the answer is a sum of four Lambert terms.
  Scene scene;
  auto img = std::make_shared<Image>(2, 2, 3);
  const float texel[2][2] = {{1, 3}, {0, 2}};  // [row][column]
  for (int y = 0; y < 2; ++y)
    for (int x = 0; x < 2; ++x) img->set_rgb(x, y, Rgb(texel[y][x]));
  Texture tex;
  tex.name = "quarters";
  tex.image = img;
  tex.filter = TextureFilter::Nearest;
  tex.wrap_u = tex.wrap_v = TextureWrap::Clamp;
  scene.textures.push_back(tex);
  const Vec3f center(0, 0, 0);
  const Vec2f size(0.8f, 0.5f);
  add_emitter(scene, make_quad(center, {0, 0, 1}, size), Rgb(1.5f), false);
  scene.materials[0].emission_texture.texture = 0;
  LightSet lights(scene);
  const LightSampleContext ctx{Vec3f(0.15f, -0.1f, 0.6f)};
  const Vec3f n = normalize(Vec3f(0.1f, 0, -1));
  const auto e = estimate_irradiance(lights, ctx, n, 400000, 4);
  // make_quad: uv = ((c0 + 1) / 2, (1 - c1) / 2) at the point center + (c0 sx, c1 sy) / 2.
  auto at_uv = [&](double u, double v) {
    return Vec3d((2 * u - 1) * 0.5 * size.x, (1 - 2 * v) * 0.5 * size.y, 0);
  };
  double ref = 0;
  for (int y = 0; y < 2; ++y)
    for (int x = 0; x < 2; ++x) {
      const double u0 = 0.5 * x, v0 = 0.5 * y;
      const std::vector<Vec3d> quarter = {at_uv(u0, v0), at_uv(u0 + 0.5, v0),
                                          at_uv(u0 + 0.5, v0 + 0.5), at_uv(u0, v0 + 0.5)};
      ref += lambert_polygon_irradiance(quarter, Vec3d(ctx.p), Vec3d(n), 1.5 * texel[y][x]);
    }
  expect_matches(e[0], ref, "textured square");
}

// --- Environments -----------------------------------------------------------------------------

TEST(LightEstimates, ConstantEnvironmentIrradianceIsPiL) {
  Scene scene;
  scene.environment.type = Environment::Type::Constant;
  scene.environment.radiance = Rgb(0.7f, 1.1f, 0.2f);
  LightSet lights(scene);
  const auto e =
      estimate_irradiance(lights, {Vec3f(0.3f, 0.1f, -2)}, normalize(Vec3f(1, 2, 3)), 200000, 5);
  expect_matches(e[0], kPiD * 0.7, "constant environment, red");
  expect_matches(e[1], kPiD * 1.1, "constant environment, green");
}

/// A 48 x 24 coloured map with a sun; rotated obliquely.
Scene coloured_map_scene() {
  auto img = std::make_shared<Image>(48, 24, 3);
  for (int y = 0; y < 24; ++y)
    for (int x = 0; x < 48; ++x)
      img->set_rgb(x, y,
                   Rgb(0.2f + 0.1f * float(x % 5), 0.3f + 0.05f * float(y % 7),
                       0.5f + 0.4f * std::sin(0.3f * float(x + y))));
  for (int y = 6; y < 8; ++y)
    for (int x = 30; x < 32; ++x) img->set_rgb(x, y, Rgb(200, 150, 90));
  Scene scene;
  scene.environment.type = Environment::Type::Image;
  scene.environment.image = img;
  scene.environment.radiance = Rgb(1.5f);
  scene.environment.world_from_env = Transform::rotate(40, {0.3f, 1, -0.2f});
  return scene;
}

/// sum_texels radiance(texel) * integral over the texel's solid angle of g(world direction),
/// by the midpoint rule in (phi, cos theta) with q^2 points per texel.
template <class G>
Vec3d integrate_over_map(const Scene& scene, const G& g, int q) {
  const Image& img = *scene.environment.image;
  const int w = img.width(), h = img.height();
  Vec3d sum(0.0);
  for (int y = 0; y < h; ++y) {
    const double c0 = std::cos(kPiD * y / h), c1 = std::cos(kPiD * (y + 1) / h);
    for (int x = 0; x < w; ++x) {
      double gs = 0;
      for (int a = 0; a < q; ++a)
        for (int b = 0; b < q; ++b) {
          const double c = c0 + (c1 - c0) * (a + 0.5) / q;
          const double u = (x + (b + 0.5) / q) / w;
          const double s = std::sqrt(std::max(0.0, 1 - c * c)), phi = 2 * kPiD * (u - 0.5);
          const Vec3f d_env(Vec3d(s * std::sin(phi), c, -s * std::cos(phi)));
          gs += g(normalize(scene.environment.world_from_env.vector(d_env)));
        }
      const double omega = (2 * kPiD / w) * (c0 - c1);
      sum += Vec3d(img.rgb(x, y)) * (gs / (q * q) * omega);
    }
  }
  return sum * double(scene.environment.radiance.x);
}

TEST(LightEstimates, EnvironmentMapMeanRadiance) {
  const Scene scene = coloured_map_scene();
  LightSet lights(scene);
  // (1 / 4 pi) integral of L: the estimator L / pdf, averaged and divided by 4 pi.
  Pcg32 rng(6, 1);
  std::array<Accumulator, 3> acc;
  for (int i = 0; i < 200000; ++i) {
    auto s = lights.sample_li(0, {Vec3f(0.f)}, next_2d(rng));
    ASSERT_TRUE(s.has_value());
    for (int c = 0; c < 3; ++c) acc[static_cast<size_t>(c)].add(s->L[c] / s->pdf / (4 * kPiD));
  }
  const Vec3d mean = integrate_over_map(
                         scene, [](const Vec3f&) { return 1.0; }, 1) /
                     (4 * kPiD);
  expect_matches(acc[0].estimate(), mean.x, "map mean radiance, red");
  expect_matches(acc[2].estimate(), mean.z, "map mean radiance, blue");
}

TEST(LightEstimates, EnvironmentMapIrradianceOnATiltedPlane) {
  const Scene scene = coloured_map_scene();
  LightSet lights(scene);
  const Vec3f n = normalize(Vec3f(0.4f, 0.8f, -0.3f));
  const auto e = estimate_irradiance(lights, {Vec3f(5, 0, 1)}, n, 400000, 7);
  // The reference: cos+ integrated over every texel (its kink at the horizon costs the
  // 16 x 16 midpoint rule ~1e-5 relative).
  const Vec3d ref = integrate_over_map(
      scene, [&](const Vec3f& d) { return std::max(0.0, double(dot(d, n))); }, 16);
  expect_matches(e[0], ref.x, "map irradiance, red");
  expect_matches(e[1], ref.y, "map irradiance, green");
}

}  // namespace
}  // namespace nrlab::testing
