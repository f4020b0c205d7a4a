// The render loop: tiles over all threads, one sampler clone per thread, each pixel sample
// started at (pixel, sample index) so the image is bit-identical for any thread count.
// Progressive: passes of samples until the target spp or the time budget is reached.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <vector>

#include "core/camera/filter.h"
#include "core/render/aov.h"
#include "core/render/film.h"
#include "core/render/integrator.h"

namespace nrlab {

struct RenderOptions {
  int spp = 16;            ///< target samples per pixel
  double max_seconds = 0;  ///< time budget; 0 = none (render all spp)
  int tile_size = 16;      ///< pixels per tile side
  /// Paths traced together by integrators that trace in waves (Integrator::traces_batches):
  /// one Embree batch per bounce over this many pixel samples of a tile. 1 = one path at a
  /// time (li()). The image is the same bits either way.
  int batch = 4096;
  bool progress = true;    ///< show a progress bar
  std::vector<Aov> aovs;   ///< AOVs rendered alongside (one extra camera ray per sample)
  /// Called after every pass with the film so far, the spp done and the seconds of rendering
  /// (the callback's own time excluded). Setting it renders in growing passes (1, 2, 4, ...,
  /// 64 spp) even without a time budget; the image is the same bits either way.
  std::function<void(const Film& film, int spp_done, double seconds)> on_pass;

  /// Reads `max_seconds`, `tile_size`, `batch` and `aovs` from the render section (spp comes from the
  /// sampler).
  static RenderOptions from_config(const Config& cfg, int spp);
};

struct RenderResult {
  Film film;
  int spp_done = 0;    ///< complete passes (every pixel has this many samples)
  double seconds = 0;  ///< wall time of the loop
  IntegratorCounters counters;
  std::unique_ptr<AovBuffers> aovs;  ///< set when options.aovs is not empty
};

/// Renders `ctx.scene` through `ctx.camera` with `integrator` (prepare()d first). `sampler`
/// is cloned per thread.
RenderResult render(const RenderContext& ctx, Integrator& integrator, const Sampler& sampler,
                    const PixelFilter& filter, const RenderOptions& options);

}  // namespace nrlab
