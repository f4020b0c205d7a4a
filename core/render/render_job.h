// The `nrlab render` job as a library function, so tests run it in-process: a render config
// (schema "render", keys in configs/README.md) in, a run folder with the resolved config, the
// image (linear EXR, display PNG), a variance estimate and summary.json out.
#pragma once

#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <string>

#include "core/accel/accel_options.h"
#include "core/base/json.h"
#include "core/camera/camera.h"
#include "core/camera/filter.h"
#include "core/config/config.h"
#include "core/experiment/job_kind.h"
#include "core/image/tonemap.h"
#include "core/render/integrator.h"
#include "core/render/renderer.h"
#include "core/sampling/sampler.h"
#include "core/scene/scene.h"

namespace nrlab {

/// A render config read and validated: the scene, film, filter, sampler, integrator, render
/// and accel options, outputs, the reference, and the camera (the config's `camera`, the
/// scene's camera named `camera_name`, or the scene's first; none if it has none). What
/// run_render_job renders, and what jobs that render many views of a scene start from.
struct RenderSetup {
  int threads = 0;  ///< `threads` (0 = all cores); applied when the job runs, not when read
  Scene scene;
  Vec2i resolution{256, 256};
  PixelFilter filter;
  std::unique_ptr<Sampler> sampler;
  std::unique_ptr<Integrator> integrator;
  RenderOptions options;
  AccelOptions accel;
  std::string name;
  bool write_exr = true, write_png = true, write_variance = true, png_alpha = false;
  ToneMapOptions tone_map;
  std::filesystem::path reference;  ///< metrics.reference (empty: none)
  std::optional<CameraDesc> camera;
};

/// Reads every key of a render config; `read_more` reads further sections before the
/// unknown-key check (a dataset config's `dataset:`). Loads the scene; changes no global state
/// (the thread count is applied by the job that runs it).
RenderSetup read_render_setup(const Config& config, const std::string& name,
                              const std::function<void()>& read_more = {});

struct RenderJobResult {
  std::filesystem::path run_dir;
  Json summary;
};

/// Runs a render job. Everything in `config` is read and validated (unknown keys, the scene,
/// the camera) before the output folder is created, so bad input leaves nothing behind.
/// `out` is the output folder (empty: runs/render/<name>-<timestamp>); `name` defaults to
/// output.name. Throws ConfigError / InputError for bad input. If rendering itself fails after
/// the folder exists, summary.json records status "failed" and the error, then it rethrows.
RenderJobResult run_render_job(const Config& config, const std::filesystem::path& out,
                               const std::string& name);

/// Reads and validates a render config as run_render_job() does (unknown keys, values, the
/// scene, the camera) without rendering or writing anything; `metrics.reference` need not exist
/// yet (a sweep's reference is rendered later). Throws ConfigError / InputError.
void check_render_config(const Config& config);

/// Adds the job kind "render" (what sweeps and reports read about this job: schema, render
/// time, RMSE against the reference, the sampler's seed, spp, check_render_config()).
void register_render_job_kind(JobKindRegistry& registry);

}  // namespace nrlab
