// The film's guards and variance, the renderer's determinism across thread counts and its
// time budget (ambient occlusion's analytic checks: tests/classical/test_ao.cpp).
// nrlab-test-labels: unit statistical
#include <algorithm>
#include <cmath>

#include "core/accel/embree_scene.h"
#include "core/base/log.h"
#include "core/base/parallel.h"
#include "core/camera/camera.h"
#include "core/config/config.h"
#include "core/lights/light.h"
#include "core/render/film.h"
#include "core/render/renderer.h"
#include "core/sampling/sampler.h"
#include "core/scene/load.h"
#include "tests/testing/render_fixture.h"
#include "tests/testing/testing.h"

namespace nrlab {
namespace {

TEST(Film, DropsAndCountsBadSamples) {
  Film film({2, 1}, true);
  FilmStats s;
  EXPECT_TRUE(film.add_sample(0, 0, {1, 2, 3}, 1, s));
  EXPECT_FALSE(film.add_sample(0, 0, {std::nanf(""), 0, 0}, 1, s));
  EXPECT_FALSE(film.add_sample(0, 0, {INFINITY, 0, 0}, 1, s));
  EXPECT_FALSE(film.add_sample(0, 0, {-1e-3f, 0, 0}, 1, s));
  EXPECT_FALSE(film.add_sample(0, 0, {1, 1, 1}, std::nanf(""), s));
  EXPECT_TRUE(film.add_sample(0, 0, {3, 2, 1}, 0, s));
  film.merge_stats(s);
  EXPECT_EQ(film.stats().samples, 6);
  EXPECT_EQ(film.stats().dropped_nan, 2);
  EXPECT_EQ(film.stats().dropped_inf, 1);
  EXPECT_EQ(film.stats().dropped_negative, 1);
  Image mean = film.mean();
  EXPECT_TRUE(mean.all_finite());
  EXPECT_FLOAT_EQ(mean.at(0, 0, 0), 2.f);
  EXPECT_FLOAT_EQ(mean.at(0, 0, 3), 0.5f);
  EXPECT_FLOAT_EQ(mean.at(1, 0, 0), 0.f);  // no samples: zero, not NaN
  // Data films (normals) accept negative values.
  Film data({1, 1}, false);
  FilmStats ds;
  EXPECT_TRUE(data.add_sample(0, 0, {-1, 0, 0}, 1, ds));
}

TEST(Film, VarianceOfTheMeanMatchesTheSamples) {
  Film film({1, 1}, true);
  FilmStats s;
  // Values 1..10: sample variance 55/6, variance of the mean 55/60.
  for (int i = 1; i <= 10; ++i) film.add_sample(0, 0, Rgb(static_cast<float>(i)), 1, s);
  EXPECT_NEAR(film.variance_of_mean().at(0, 0, 0), 55.0 / 60.0, 1e-6);
}

using Fixture = testing::RenderFixture;
using testing::make_render_fixture;
constexpr auto yaml = &testing::yaml_config;

TEST(Renderer, BitIdenticalForAnyThreadCount) {
  // Every registered sampler with the path tracer, and every integrator core registers with the
  // default sampler, on a scene with glass, metal, textures and every kind of light (every
  // integrator of every library: tests/scripts/test_registered_components.cpp).
  set_log_level(LogLevel::Warn);
  Fixture f =
      make_render_fixture((testing::source_dir() / "configs/scenes/example.yaml").string(), {40, 30});
  RenderContext ctx = f.ctx();
  PixelFilter filter = PixelFilter::from_config(yaml("filter: gaussian"));
  std::vector<std::pair<std::string, std::string>> cases;
  for (const auto& s : sampler_registry().names()) cases.emplace_back(s, "path");
  for (const auto& i : integrator_registry().names()) cases.emplace_back("sobol", i);
  for (const auto& [sampler_type, integrator_type] : cases) {
    auto sampler = create_sampler(yaml("type: " + sampler_type + "\nspp: 8\n"));
    auto integrator = create_integrator(yaml("type: " + integrator_type + "\n"));
    RenderOptions o;
    o.spp = 8;
    o.progress = false;
    o.aovs = {Aov::Albedo, Aov::Depth};
    std::vector<float> first, first_aov;
    for (int threads : {1, 2, 3}) {
      set_num_threads(threads);
      o.tile_size = threads == 3 ? 7 : 16;  // tile size does not matter either
      RenderResult r = render(ctx, *integrator, *sampler, filter, o);
      Image img = r.film.mean();
      if (first.empty()) {
        first = img.values();
        first_aov = r.aovs->image(Aov::Albedo).values();
      } else {
        EXPECT_EQ(img.values(), first)
            << sampler_type << "/" << integrator_type << " with " << threads << " threads";
        EXPECT_EQ(r.aovs->image(Aov::Albedo).values(), first_aov);
      }
    }
  }
  set_num_threads(0);
  set_log_level(LogLevel::Info);
}

TEST(Renderer, WavefrontBatchesGiveTheImageOfOnePathAtATime) {
  // The path tracer traces batches of paths in waves (one Embree batch per bounce); each path
  // draws and adds its terms in the order of the one-path loop, so the image, the variance and
  // every counter are the same bits for any batch size: whole tiles, batches that split a
  // pixel's samples (7), with the inline Sobol and the generic sampler interface, on a scene
  // with glass, metal, textures and every kind of light and on the Cornell box.
  set_log_level(LogLevel::Warn);
  for (const std::string& scene : {(testing::source_dir() / "configs/scenes/example.yaml").string(),
                                  std::string("builtin:cornell_box")}) {
    Fixture f = make_render_fixture(scene, {24, 20});
    RenderContext ctx = f.ctx();
    // The last case turns the lights off: the specialization that draws no light samples
    // (4 dimensions per bounce instead of 7), seen through the counters.
    for (const auto& [sampler_type, integrator_yaml] :
         std::vector<std::pair<std::string, std::string>>{
             {"sobol", "type: path\nmax_depth: 6\n"},
             {"independent", "type: path\nmax_depth: 6\n"},
             {"sobol", "type: path\nmax_depth: 6\neffects: {area_lights: false, delta_lights: false,"
                       " environment: false}\n"}}) {
      auto sampler = create_sampler(yaml("type: " + sampler_type + "\nspp: 6\n"));
      auto integrator = create_integrator(yaml(integrator_yaml));
      ASSERT_TRUE(integrator->traces_batches());
      RenderOptions o;
      o.spp = 6;
      o.progress = false;
      std::vector<float> first, first_var;
      IntegratorCounters c0;
      for (int batch : {1, 7, 4096}) {
        o.batch = batch;
        RenderResult r = render(ctx, *integrator, *sampler, PixelFilter{}, o);
        const std::vector<float> img = r.film.mean().values(), var = r.film.variance_of_mean().values();
        if (batch == 1) {
          first = img;
          first_var = var;
          c0 = r.counters;
          continue;
        }
        EXPECT_EQ(img, first) << scene << " " << sampler_type << " " << integrator_yaml << " batch " << batch;
        EXPECT_EQ(var, first_var) << scene << " " << sampler_type << " batch " << batch;
        EXPECT_EQ(r.counters.camera_rays, c0.camera_rays);
        EXPECT_EQ(r.counters.secondary_rays, c0.secondary_rays);
        EXPECT_EQ(r.counters.shadow_rays, c0.shadow_rays);
        EXPECT_EQ(r.counters.bounces, c0.bounces);
        EXPECT_EQ(r.counters.emitter_hits, c0.emitter_hits);
        EXPECT_EQ(r.counters.refraction_events, c0.refraction_events);
        EXPECT_EQ(r.counters.rr_terminated, c0.rr_terminated);
        EXPECT_EQ(r.counters.bsdf_failures, c0.bsdf_failures);
      }
      EXPECT_GT(c0.rr_terminated, 0) << "paths long enough for Russian roulette";
    }
  }
  set_log_level(LogLevel::Info);
}

TEST(Renderer, TimeBudgetStopsAfterAPass) {
  Fixture f = make_render_fixture("builtin:cornell_box", {16, 16});
  RenderContext ctx = f.ctx();
  auto sampler = create_sampler(yaml("spp: 100000\n"));
  auto integrator = create_integrator(yaml("type: normals\n"));
  RenderOptions o;
  o.spp = 100000;
  o.max_seconds = 0.05;
  o.progress = false;
  RenderResult r = render(ctx, *integrator, *sampler, PixelFilter{}, o);
  EXPECT_GE(r.spp_done, 1);
  EXPECT_LT(r.spp_done, 100000);
  // Every pixel has exactly spp_done samples: passes are never cut short.
  for (int y = 0; y < 16; ++y)
    for (int x = 0; x < 16; ++x)
      ASSERT_EQ(r.film.sample_count(x, y), static_cast<uint32_t>(r.spp_done));
}

TEST(Renderer, PassCallbackSeesEveryPassAndLeavesTheImageUnchanged) {
  Fixture f = make_render_fixture("builtin:cornell_box", {12, 10});
  RenderContext ctx = f.ctx();
  auto sampler = create_sampler(yaml("type: sobol\nspp: 20\n"));
  auto integrator = create_integrator(yaml("type: path\nmax_depth: 3\n"));
  RenderOptions o;
  o.spp = 20;
  o.progress = false;
  const std::vector<float> one_pass = render(ctx, *integrator, *sampler, PixelFilter{}, o).film.mean().values();
  std::vector<int> passes;
  std::vector<double> seconds;
  o.on_pass = [&](const Film& film, int spp_done, double s) {
    passes.push_back(spp_done);
    seconds.push_back(s);
    EXPECT_EQ(film.sample_count(3, 4), static_cast<uint32_t>(spp_done));
  };
  RenderResult r = render(ctx, *integrator, *sampler, PixelFilter{}, o);
  // Growing passes 1, 2, 4, 8, then the rest; the same samples, so the same bits.
  EXPECT_EQ(passes, (std::vector<int>{1, 3, 7, 15, 20}));
  EXPECT_TRUE(std::is_sorted(seconds.begin(), seconds.end()));
  EXPECT_LE(seconds.back(), r.seconds + 1e-9);
  EXPECT_EQ(r.film.mean().values(), one_pass);
}

}  // namespace
}  // namespace nrlab
