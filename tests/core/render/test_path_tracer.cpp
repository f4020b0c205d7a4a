// The path tracer against known answers: white furnace, a closed emissive room (the geometric
// series of bounces), analytic direct lighting from disk and sphere lights with each sampling
// strategy, convergence at 1/sqrt(spp), the light-leak scene, the effect analysis (refraction
// code never runs on a scene without glass, and forcing it on changes nothing but time), and
// hard cases that must never produce NaN or Inf.
//
// Statistical tolerances: means are compared within 4 standard errors estimated from the
// film's per-pixel variance (false-failure rate ~6e-5 per check); per-pixel checks use
// 6 standard errors (~2e-9 per pixel).
// nrlab-test-labels: statistical
#include <cmath>
#include <map>
#include <set>

#include "core/accel/embree_scene.h"
#include "core/base/log.h"
#include "core/base/parallel.h"
#include "core/camera/camera.h"
#include "core/config/config.h"
#include "core/image/metrics.h"
#include "core/lights/light.h"
#include "core/render/effects.h"
#include "core/render/renderer.h"
#include "core/sampling/sampler.h"
#include "core/scene/load.h"
#include "tests/testing/render_fixture.h"
#include "tests/testing/testing.h"

namespace nrlab {
namespace {

Config yaml(const std::string& text) {
  return Config::parse(text, "<test>", "");
}

/// A scene, its BVH, lights and camera, ready to render.
using Rig = testing::RenderFixture;
constexpr auto make_rig = [](Scene scene, Vec2i res) {
  return testing::make_render_fixture(std::move(scene), res);
};

Rig make_rig_yaml(const std::string& scene_yaml, Vec2i res) {
  return make_rig(load_scene(Config::parse(scene_yaml, "<test scene>", "scene"), "<test scene>"),
                  res);
}

RenderResult run(const Rig& s, const std::string& integrator_yaml, int spp, uint64_t seed = 0,
                 const std::string& sampler = "independent") {
  auto integrator = create_integrator(yaml(integrator_yaml));
  auto smp = create_sampler(yaml(format("type: {}\nspp: {}\nseed: {}\n", sampler, spp, seed)));
  RenderOptions o;
  o.spp = spp;
  o.progress = false;
  return render(s.ctx(), *integrator, *smp, PixelFilter{}, o);
}

/// Mean of channel 0 over all pixels and its standard error from the per-pixel variances.
std::pair<double, double> image_mean(const RenderResult& r) {
  Image mean = r.film.mean(), var = r.film.variance_of_mean();
  double m = 0, v = 0;
  const double n = static_cast<double>(mean.pixel_count());
  for (int y = 0; y < mean.height(); ++y)
    for (int x = 0; x < mean.width(); ++x) {
      m += mean.at(x, y, 0) / n;
      v += var.at(x, y, 0) / (n * n);
    }
  return {m, std::sqrt(v)};
}

TEST(PathTracer, WhiteFurnaceRendersOneEverywhere) {
  // Albedo 1 in a uniform environment of radiance 1: every path carries exactly the
  // environment's radiance, whatever the bounces (energy conservation), with Russian roulette.
  Rig s = make_rig(load_scene("builtin:white_furnace"), {16, 16});
  RenderResult r = run(s, "type: path\nmax_depth: 256\n", 64);
  Image mean = r.film.mean(), var = r.film.variance_of_mean();
  for (int y = 0; y < 16; ++y)
    for (int x = 0; x < 16; ++x)
      EXPECT_NEAR(mean.at(x, y, 0), 1.0, 6 * std::sqrt(var.at(x, y, 0)) + 1e-5) << x << "," << y;
  auto [m, se] = image_mean(r);
  EXPECT_NEAR(m, 1.0, 4 * se + 1e-6);
  EXPECT_EQ(
      r.film.stats().dropped_nan + r.film.stats().dropped_inf + r.film.stats().dropped_negative, 0);
}

TEST(PathTracer, FurnaceWithHalfAlbedoMatchesTheSeries) {
  // A convex diffuse sphere of albedo a in radiance 1 reflects a (one bounce: nothing it reflects
  // can hit it again). Pixels mix the sphere (a) and the background (1) by coverage alpha.
  Scene scene = load_scene("builtin:white_furnace");
  scene.materials[0].base_color = Rgb(0.5f);
  Rig s = make_rig(std::move(scene), {16, 16});
  RenderResult r = run(s, "type: path\nmax_depth: 64\n", 64);
  Image mean = r.film.mean(), var = r.film.variance_of_mean();
  for (int y = 0; y < 16; ++y)
    for (int x = 0; x < 16; ++x) {
      double expected = 1.0 - 0.5 * mean.at(x, y, 3);
      EXPECT_NEAR(mean.at(x, y, 0), expected, 6 * std::sqrt(var.at(x, y, 0)) + 1e-4)
          << x << "," << y;
    }
  // Inside a closed emissive diffuse room of albedo a and emission E, radiance is the series
  // E (1 + a + a^2 + ...) = E / (1 - a): every bounce, and Russian roulette, is tested.
  Rig room = make_rig_yaml(
      "materials: [{name: m, base_color: 0.5, emission: 1}]\n"
      "objects: [{type: sphere, radius: 1, flip_normals: true, material: m}]\n"
      "camera: {position: [0, 0, 0], look_at: [0, 0, -1], fov: 90}\n",
      {8, 8});
  RenderResult rr = run(room, "type: path\nmax_depth: 1024\n", 256);
  auto [m, se] = image_mean(rr);
  EXPECT_NEAR(m, 2.0, 4 * se + 1e-5) << "standard error " << se;
  EXPECT_GT(rr.counters.rr_terminated, 0);  // Russian roulette ended the long paths
}

/// Direct lighting of a diffuse floor point under a light, seen by a camera looking straight
/// down at it with a tiny field of view. Returns (mean, standard error) for a strategy.
std::pair<double, double> direct_light(const std::string& light_object,
                                       const std::string& strategy) {
  std::string scene =
      "materials:\n"
      "  - {name: floor, base_color: 0.8}\n"
      "  - {name: lamp, base_color: 0, emission: 1}\n"
      "objects:\n"
      "  - {type: quad, size: [100, 100], material: floor}\n"
      "  - " +
      light_object +
      "\n"
      "camera: {position: [0, 0.2, 0], look_at: [0, 0, 0], up: [0, 0, -1], fov: 0.1}\n";
  Rig s = make_rig_yaml(scene, {4, 4});
  RenderResult r = run(s, "type: direct\nstrategy: " + strategy + "\n", 4096, 7);
  return image_mean(r);
}

TEST(PathTracer, DirectLightingMatchesClosedFormsWithEveryStrategy) {
  // Disk of radius R at height h with radiance Le, on axis: E = pi Le R^2 / (R^2 + h^2), and a
  // Lambertian floor of albedo a reflects L = a E / pi. The disk is a 2048-gon: its area is
  // smaller than the circle's by 1.6e-6 (relative).
  const double a = 0.8, R = 0.5, h = 1.0;
  const double disk_expected = a * R * R / (R * R + h * h);
  // A sphere of radius r at distance d subtends E = pi Le (r / d)^2 on a plane facing it (fully
  // above the horizon). The 256 x 128 UV sphere's silhouette is a 256-gon inscribed in the
  // circle (area smaller by 1e-4 relative), allowed for below.
  const double r = 0.3, d = 1.5;
  const double sphere_expected = a * (r / d) * (r / d);
  for (const char* strategy : {"mis", "light", "bsdf"}) {
    auto [m_disk, se_disk] =
        direct_light(format("{{type: disk, center: [0, {}, 0], normal: [0, -1, 0], radius: {}, "
                            "segments: 2048, material: lamp}}",
                            h, R),
                     strategy);
    EXPECT_NEAR(m_disk, disk_expected, 4 * se_disk + 2e-6 * disk_expected) << strategy;
    auto [m_sph, se_sph] = direct_light(format("{{type: sphere, center: [0, {}, 0], radius: {}, "
                                               "segments: 256, rings: 128, material: lamp}}",
                                               d, r),
                                        strategy);
    EXPECT_NEAR(m_sph, sphere_expected, 4 * se_sph + 2e-4 * sphere_expected) << strategy;
  }
}

TEST(PathTracer, ErrorFallsAsOneOverSqrtSpp) {
  set_log_level(LogLevel::Warn);
  Rig s = make_rig(load_scene("builtin:cornell_box"), {24, 24});
  Image reference = run(s, "type: path\n", 2048, 99).film.mean().with_channels(3);
  std::vector<double> log_spp, log_rmse;
  for (int spp : {4, 16, 64}) {
    Image img = run(s, "type: path\n", spp, 1).film.mean().with_channels(3);
    log_spp.push_back(std::log(spp));
    log_rmse.push_back(std::log(rmse(img, reference)));
  }
  // Least-squares slope of log RMSE against log spp.
  double mx = 0, my = 0;
  for (size_t i = 0; i < log_spp.size(); ++i) {
    mx += log_spp[i] / 3;
    my += log_rmse[i] / 3;
  }
  double sxy = 0, sxx = 0;
  for (size_t i = 0; i < log_spp.size(); ++i) {
    sxy += (log_spp[i] - mx) * (log_rmse[i] - my);
    sxx += (log_spp[i] - mx) * (log_spp[i] - mx);
  }
  EXPECT_NEAR(sxy / sxx, -0.5, 0.1);
  set_log_level(LogLevel::Info);
}

TEST(PathTracer, NoLightLeaksThroughTheThinWall) {
  // Every pixel of the right room is exactly black: the only light is behind a 2 mm wall.
  Rig s = make_rig(load_scene("builtin:thin_wall_leak"), {32, 24});
  RenderResult r = run(s, "type: path\n", 16);
  Image mean = r.film.mean();
  int leaks = 0;
  for (int y = 0; y < mean.height(); ++y)
    for (int x = 0; x < mean.width(); ++x)
      for (int c = 0; c < 3; ++c) leaks += mean.at(x, y, c) != 0.f;
  EXPECT_EQ(leaks, 0) << "pixels with light in the dark room";
  EXPECT_GT(r.counters.shadow_rays, 0);
}

TEST(PathTracer, RefractionCodeRunsOnlyWhenTheSceneHasGlass) {
  set_log_level(LogLevel::Warn);
  Rig s = make_rig(load_scene("builtin:glossy_metal"), {24, 16});
  RenderResult analyzed = run(s, "type: path\n", 64, 3);
  RenderResult forced = run(s, "type: path\neffects: {refraction: true}\n", 64, 3);
  // The disabled path never ran; forced on, it ran at every bounce (and found no glass).
  EXPECT_EQ(analyzed.counters.refraction_checks, 0);
  EXPECT_EQ(forced.counters.refraction_checks,
            forced.counters.bounces - forced.counters.bsdf_failures);
  EXPECT_GT(forced.counters.bounces, 0);
  EXPECT_EQ(forced.counters.refraction_events, 0);
  // The images agree within noise: the mean squared difference over the pixels' combined
  // variances is ~1 (it would be >> 1 for a systematic difference).
  Image a = analyzed.film.mean(), b = forced.film.mean();
  Image va = analyzed.film.variance_of_mean(), vb = forced.film.variance_of_mean();
  double z2 = 0;
  int n = 0;
  for (int y = 0; y < a.height(); ++y)
    for (int x = 0; x < a.width(); ++x)
      for (int c = 0; c < 3; ++c) {
        double v = va.at(x, y, c) + vb.at(x, y, c);
        if (v <= 0) continue;
        z2 += (a.at(x, y, c) - b.at(x, y, c)) * (a.at(x, y, c) - b.at(x, y, c)) / v;
        ++n;
      }
  ASSERT_GT(n, 100);
  EXPECT_LT(z2 / n, 1.5) << "normalized squared difference " << z2 / n;
  // On the glass scene the analysis turns refraction on and the path runs.
  Rig glass = make_rig(load_scene("builtin:glass_caustics"), {16, 16});
  RenderResult g = run(glass, "type: path\n", 4);
  EXPECT_GT(g.counters.refraction_events, 0);
  set_log_level(LogLevel::Info);
}

TEST(PathTracer, EffectAnalysisOfTheBuiltinScenes) {
  std::map<std::string, Scene> scenes;
  auto on = [&](const std::string& name, int depth = 16) {
    if (!scenes.count(name)) scenes[name] = load_scene("builtin:" + name);
    auto e = analyze_effects(scenes[name], depth).enabled();
    return std::set<std::string>(e.begin(), e.end());
  };
  auto cornell = on("cornell_box");
  EXPECT_TRUE(cornell.count("area_lights") && cornell.count("diffuse") &&
              cornell.count("indirect"));
  EXPECT_FALSE(cornell.count("refraction") || cornell.count("specular") ||
               cornell.count("environment") || cornell.count("caustics"));
  auto glass = on("glass_caustics");
  EXPECT_TRUE(glass.count("refraction") && glass.count("caustics") && glass.count("specular"));
  auto furnace = on("white_furnace");
  EXPECT_TRUE(furnace.count("environment"));
  EXPECT_FALSE(furnace.count("area_lights"));
  EXPECT_TRUE(on("benchmark_object").count("textures"));
  EXPECT_TRUE(on("benchmark_object").count("delta_lights"));
  EXPECT_FALSE(on("cornell_box", 1).count("indirect"));
  Effects e = analyze_effects(scenes["cornell_box"], 16);
  EXPECT_EQ(e.reasons.size(), effect_names().size());
  NR_EXPECT_THROW_MSG(force_effect(e, "refractoin", true), ConfigError,
                      "did you mean 'refraction'?");
}

TEST(PathTracer, HardCasesNeverProduceNanOrInf) {
  set_log_level(LogLevel::Warn);
  const char* scenes[] = {
      // A very bright, tiny light.
      "materials: [{name: m}, {name: l, base_color: 0, emission: 1e7}]\n"
      "objects: [{type: quad, size: [4, 4], material: m}, "
      "{type: quad, center: [0, 1, 0], normal: [0, -1, 0], size: [1e-4, 1e-4], material: l}]\n"
      "camera: {position: [0, 0.5, 2], look_at: [0, 0, 0]}\n",
      // Camera rays grazing a plane (camera in the plane of the floor) and a zero-area triangle.
      "materials: [{name: m}]\n"
      "objects: [{type: quad, size: [10, 10], material: m}, "
      "{type: polygon, material: m, vertices: [[0, 0.5, 0], [1, 0.5, 0], [0, 1.5, 0]]}]\n"
      "lights: [{type: point, position: [0, 2, 0], intensity: 10}]\n"
      "environment: {type: constant, radiance: 0.5}\n"
      "camera: {position: [0, 0, 3], look_at: [0, 0, 0]}\n",
      // The camera inside a closed double-sided glossy box, with glass inside.
      "materials: [{name: m, type: pbr, roughness: 0.05, metallic: 1, double_sided: true},"
      " {name: g, type: dielectric, ior: 2.4}, {name: l, emission: 5, double_sided: true}]\n"
      "objects: [{type: box, size: [2, 2, 2], material: m}, {type: icosphere, radius: 0.3, "
      "material: g},"
      " {type: quad, center: [0, 0.99, 0], normal: [0, -1, 0], size: [0.5, 0.5], material: l}]\n"
      "camera: {position: [0.5, 0.2, 0.6], look_at: [0, 0, 0]}\n",
  };
  for (const char* text : scenes) {
    Rig s = make_rig_yaml(text, {16, 16});
    RenderResult r = run(s, "type: path\nmax_depth: 32\n", 16);
    EXPECT_EQ(r.film.stats().dropped_nan, 0) << text;
    EXPECT_EQ(r.film.stats().dropped_inf, 0) << text;
    EXPECT_EQ(r.film.stats().dropped_negative, 0) << text;
    EXPECT_TRUE(r.film.mean().all_finite());
  }
  // Wildly wrong shading normals (perpendicular to the faces) on a lit diffuse quad: no
  // negative or non-finite values, and no light through the back side.
  Scene scene = load_scene(
      Config::parse("materials: [{name: m}]\nobjects: [{type: quad, size: [2, 2], material: m}]\n"
                    "lights: [{type: point, position: [0, 1, 0], intensity: 1}]\n"
                    "camera: {position: [0, -2, 0.01], look_at: [0, 0, 0]}\n",
                    "<test>", "scene"),
      "<test>");
  for (auto& n : scene.meshes[0].normals) n = normalize(Vec3f(1, 0.01f, 0));
  Rig s = make_rig(std::move(scene), {8, 8});
  RenderResult r = run(s, "type: path\n", 16);
  EXPECT_EQ(
      r.film.stats().dropped_nan + r.film.stats().dropped_inf + r.film.stats().dropped_negative, 0);
  for (int y = 0; y < 8; ++y)
    for (int x = 0; x < 8; ++x)
      EXPECT_EQ(r.film.mean().at(x, y, 0), 0.f) << "light through the back side";
  set_log_level(LogLevel::Info);
}

}  // namespace
}  // namespace nrlab
