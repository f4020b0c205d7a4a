// The `nrlab render` job as a library function, so tests run it in-process: a render config
// (schema "render", keys in configs/README.md) in, a run folder with the resolved config, the
// image (linear EXR, display PNG), a variance estimate and summary.json out.
#pragma once

#include <filesystem>
#include <string>

#include "core/base/json.h"
#include "core/config/config.h"

namespace nrlab {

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

}  // namespace nrlab
