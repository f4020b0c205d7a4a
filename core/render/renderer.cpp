#include "core/render/renderer.h"

#include <atomic>
#include <cmath>
#include <mutex>
#include <vector>

#include "core/accel/embree_scene.h"
#include "core/base/log.h"
#include "core/base/parallel.h"
#include "core/base/progress.h"
#include "core/base/stats.h"
#include "core/camera/camera.h"
#include "core/config/config.h"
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
  return o;
}

RenderResult render(const RenderContext& ctx, const Integrator& integrator, const Sampler& sampler,
                    const PixelFilter& filter, const RenderOptions& options) {
  const Vec2i res = ctx.camera.resolution();
  RenderResult result{Film(res, integrator.outputs_radiance())};
  const int ts = options.tile_size;
  const int tiles_x = (res.x + ts - 1) / ts, tiles_y = (res.y + ts - 1) / ts;
  const int64_t n_tiles = static_cast<int64_t>(tiles_x) * tiles_y;

  // One sampler clone and one set of tallies per thread.
  const int n_threads = num_threads();
  std::vector<std::unique_ptr<Sampler>> samplers;
  for (int t = 0; t < n_threads; ++t) samplers.push_back(sampler.clone());
  std::vector<IntegratorCounters> counters(static_cast<size_t>(n_threads));
  std::vector<FilmStats> film_stats(static_cast<size_t>(n_threads));

  // Passes: all spp at once without a time budget; otherwise growing passes (1, 2, 4, ...
  // samples) so the budget is checked often early and rarely later.
  Stopwatch watch;
  ProgressBar bar("render", static_cast<int64_t>(res.x) * res.y * options.spp, "samples",
                  options.progress ? ProgressBar::Mode::Auto : ProgressBar::Mode::Silent);
  int done = 0;
  int pass_spp = options.max_seconds > 0 ? 1 : options.spp;
  while (done < options.spp) {
    const int first = done, count = std::min(pass_spp, options.spp - done);
    parallel_for(n_tiles, 1, [&](int64_t begin, int64_t end, int thread) {
      Sampler& s = *samplers[static_cast<size_t>(thread)];
      IntegratorCounters& c = counters[static_cast<size_t>(thread)];
      FilmStats& fs = film_stats[static_cast<size_t>(thread)];
      for (int64_t tile = begin; tile < end; ++tile) {
        const int x0 = static_cast<int>(tile % tiles_x) * ts,
                  y0 = static_cast<int>(tile / tiles_x) * ts;
        const int x1 = std::min(res.x, x0 + ts), y1 = std::min(res.y, y0 + ts);
        for (int y = y0; y < y1; ++y)
          for (int x = x0; x < x1; ++x)
            for (int i = first; i < first + count; ++i) {
              s.start_pixel_sample({x, y}, i);
              Vec2f offset = filter.sample(s.get_pixel_2d());
              Vec2f p_film(static_cast<float>(x) + 0.5f + offset.x,
                           static_cast<float>(y) + 0.5f + offset.y);
              LiSample li = integrator.li(ctx.camera.generate_ray(p_film), s, ctx, c);
              result.film.add_sample(x, y, li.value, li.alpha, fs);
            }
        bar.update(static_cast<int64_t>(x1 - x0) * (y1 - y0) * count);
      }
      // Embree buffers single-ray counts per thread; publish them while on this thread.
      EmbreeScene::flush_thread_counters();
    });
    done += count;
    if (options.max_seconds > 0) {
      if (watch.seconds() >= options.max_seconds) break;
      pass_spp = std::min(pass_spp * 2, 64);
    }
  }
  bar.done();
  result.spp_done = done;
  result.seconds = watch.seconds();

  // Merge per-thread tallies and publish them as named counters.
  for (int t = 0; t < n_threads; ++t) {
    result.counters.camera_rays += counters[static_cast<size_t>(t)].camera_rays;
    result.counters.secondary_rays += counters[static_cast<size_t>(t)].secondary_rays;
    result.film.merge_stats(film_stats[static_cast<size_t>(t)]);
  }
  counter("render.camera_rays").add(result.counters.camera_rays);
  counter("render.secondary_rays").add(result.counters.secondary_rays);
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
