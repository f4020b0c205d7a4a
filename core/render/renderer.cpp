#include "core/render/renderer.h"

#include <atomic>
#include <cmath>
#include <mutex>
#include <vector>

#include "core/accel/embree_scene.h"
#include "core/base/check.h"
#include "core/base/log.h"
#include "core/base/parallel.h"
#include "core/base/progress.h"
#include "core/base/stats.h"
#include "core/camera/camera.h"
#include "core/config/config.h"
#include "core/lights/light.h"
#include "core/sampling/sampler.h"

namespace nrlab {

RenderOptions RenderOptions::from_config(const Config& cfg, int spp) {
  RenderOptions o;
  o.spp = spp;
  o.max_seconds = cfg.get<double>("max_seconds", 0.0);
  if (!(o.max_seconds >= 0) || !std::isfinite(o.max_seconds))
    cfg.fail("max_seconds", "must be >= 0 (0 = no limit)");
  o.tile_size = cfg.get<int>("tile_size", 16);
  if (o.tile_size < 1 || o.tile_size > 1024) cfg.fail("tile_size", "must be in [1, 1024]");
  o.batch = cfg.get<int>("batch", o.batch);
  if (o.batch < 1 || o.batch > 65536) cfg.fail("batch", "must be in [1, 65536] (1 = one path at a time)");
  o.aovs = parse_aovs(cfg, "aovs");
  return o;
}

RenderResult render(const RenderContext& ctx, Integrator& integrator, const Sampler& sampler,
                    const PixelFilter& filter, const RenderOptions& options) {
  const Vec2i res = ctx.camera.resolution();
  NR_CHECK_MSG(!integrator.needs_lights() || ctx.lights, "integrator {} needs the scene's lights",
               integrator.name());
  NR_CHECK_MSG(!ctx.ray_log || num_threads() == 1, "recording rays needs one thread, not {}",
               num_threads());
  integrator.prepare(ctx);
  counter("render.images").add(1);  // what checking a config must never do
  RenderResult result{Film(res, integrator.outputs_radiance())};
  if (!options.aovs.empty()) result.aovs = std::make_unique<AovBuffers>(res, options.aovs);
  AovBuffers* aovs = result.aovs.get();
  const int ts = options.tile_size;
  const int tiles_x = (res.x + ts - 1) / ts, tiles_y = (res.y + ts - 1) / ts;
  const int64_t n_tiles = static_cast<int64_t>(tiles_x) * tiles_y;

  // One sampler clone and one set of tallies per thread; in batches, one clone per path.
  const int n_threads = num_threads();
  std::vector<std::unique_ptr<Sampler>> samplers;
  for (int t = 0; t < n_threads; ++t) samplers.push_back(sampler.clone());
  const bool batched = integrator.traces_batches() && options.batch > 1;
  const size_t batch = batched ? static_cast<size_t>(options.batch) : 0;
  struct BatchScratch {
    std::vector<std::unique_ptr<Sampler>> owned;
    std::vector<Sampler*> samplers;
    std::vector<Ray> rays;
    std::vector<LiSample> out;
    std::vector<Vec2i> pixels;
  };
  std::vector<BatchScratch> batches(batched ? static_cast<size_t>(n_threads) : 0);
  for (BatchScratch& b : batches) {
    for (size_t k = 0; k < batch; ++k) {
      b.owned.push_back(sampler.clone());
      b.samplers.push_back(b.owned.back().get());
    }
    b.rays.reserve(batch);
    b.out.resize(batch);
    b.pixels.reserve(batch);
  }
  std::vector<IntegratorCounters> counters(static_cast<size_t>(n_threads));
  std::vector<FilmStats> film_stats(static_cast<size_t>(n_threads));

  // Passes: all spp at once without a time budget; otherwise growing passes (1, 2, 4, ...
  // samples) so the budget is checked often early and rarely later.
  Stopwatch watch;
  ProgressBar bar("render", static_cast<int64_t>(res.x) * res.y * options.spp, "samples",
                  options.progress ? ProgressBar::Mode::Auto : ProgressBar::Mode::Silent);
  int done = 0;
  const bool progressive = options.max_seconds > 0 || options.on_pass;
  int pass_spp = progressive ? 1 : options.spp;
  double callback_seconds = 0;  // spent in on_pass, not rendering
  while (done < options.spp) {
    const int first = done, count = std::min(pass_spp, options.spp - done);
    parallel_for(n_tiles, 1, [&](int64_t begin, int64_t end, int thread) {
      Sampler& s = *samplers[static_cast<size_t>(thread)];
      IntegratorCounters& c = counters[static_cast<size_t>(thread)];
      FilmStats& fs = film_stats[static_cast<size_t>(thread)];
      FilmStats aov_stats;  // AOVs are data: their samples are not part of the film's tally
      for (int64_t tile = begin; tile < end; ++tile) {
        const int x0 = static_cast<int>(tile % tiles_x) * ts,
                  y0 = static_cast<int>(tile / tiles_x) * ts;
        const int x1 = std::min(res.x, x0 + ts), y1 = std::min(res.y, y0 + ts);
        // One pixel sample's camera ray (and its AOVs), drawn from `ps` started for it.
        auto camera_sample = [&](Sampler& ps, int x, int y, int i) {
          ps.start_pixel_sample({x, y}, i);
          Vec2f offset = filter.sample(ps.get_pixel_2d());
          Vec2f p_film(static_cast<float>(x) + 0.5f + offset.x,
                       static_cast<float>(y) + 0.5f + offset.y);
          Ray camera_ray = ctx.camera.generate_ray(p_film);
          if (aovs) aovs->add(x, y, i, camera_ray, ctx, aov_stats);
          return camera_ray;
        };
        // In batches, the tile's pixel samples are collected in the same order (pixel by
        // pixel, samples in order), each with its own sampler, and the film adds them in it.
        BatchScratch* b = batched ? &batches[static_cast<size_t>(thread)] : nullptr;
        auto flush = [&] {
          const size_t n = b->rays.size();
          integrator.li_batch(b->rays, std::span<Sampler* const>(b->samplers.data(), n), ctx, c,
                              std::span<LiSample>(b->out.data(), n));
          for (size_t k = 0; k < n; ++k)
            result.film.add_sample(b->pixels[k].x, b->pixels[k].y, b->out[k].value, b->out[k].alpha, fs);
          b->rays.clear();
          b->pixels.clear();
        };
        for (int y = y0; y < y1; ++y)
          for (int x = x0; x < x1; ++x)
            for (int i = first; i < first + count; ++i) {
              if (b) {
                b->rays.push_back(camera_sample(*b->samplers[b->rays.size()], x, y, i));
                b->pixels.push_back({x, y});
                if (b->rays.size() == batch) flush();
              } else {
                LiSample li = integrator.li(camera_sample(s, x, y, i), s, ctx, c);
                result.film.add_sample(x, y, li.value, li.alpha, fs);
              }
            }
        if (b && !b->rays.empty()) flush();
        bar.update(static_cast<int64_t>(x1 - x0) * (y1 - y0) * count);
      }
      // Embree and the lights buffer their counts per thread; publish them while on this thread.
      EmbreeScene::flush_thread_counters();
      LightSet::flush_thread_counters();
    });
    done += count;
    if (options.on_pass) {
      const double before = watch.seconds();
      options.on_pass(result.film, done, before - callback_seconds);
      callback_seconds += watch.seconds() - before;
    }
    if (progressive) {
      if (options.max_seconds > 0 && watch.seconds() - callback_seconds >= options.max_seconds) break;
      pass_spp = std::min(pass_spp * 2, 64);
    }
  }
  bar.done();
  result.spp_done = done;
  result.seconds = watch.seconds() - callback_seconds;

  // Merge per-thread tallies and publish them as named counters.
  for (int t = 0; t < n_threads; ++t) {
    result.counters.add(counters[static_cast<size_t>(t)]);
    result.film.merge_stats(film_stats[static_cast<size_t>(t)]);
  }
  const IntegratorCounters& c = result.counters;
  counter("render.camera_rays").add(c.camera_rays);
  counter("render.secondary_rays").add(c.secondary_rays);
  counter("render.shadow_rays").add(c.shadow_rays);
  counter("render.bounces").add(c.bounces);
  counter("render.light_samples").add(c.light_samples);
  counter("render.emitter_hits").add(c.emitter_hits);
  counter("render.refraction_checks").add(c.refraction_checks);
  counter("render.refraction_events").add(c.refraction_events);
  counter("render.rr_terminated").add(c.rr_terminated);
  counter("render.bsdf_failures").add(c.bsdf_failures);
  const FilmStats& s = result.film.stats();
  counter("film.samples").add(s.samples);
  counter("film.dropped_nan").add(s.dropped_nan);
  counter("film.dropped_inf").add(s.dropped_inf);
  counter("film.dropped_negative").add(s.dropped_negative);
  if (s.dropped_nan + s.dropped_inf + s.dropped_negative > 0)
    log_warn("film dropped {} NaN, {} infinite and {} negative samples of {}", s.dropped_nan,
             s.dropped_inf, s.dropped_negative, s.samples);
  return result;
}

}  // namespace nrlab
