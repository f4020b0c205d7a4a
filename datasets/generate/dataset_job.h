// `nrlab dataset CONFIG`: renders the train, val and test views of a scene with the path
// tracer into the Blender / instant-ngp format (transforms_{train,val,test}.json, sRGB PNG with
// optional alpha from coverage), plus linear EXR and depth and normal AOVs. A dataset config is
// a render config (scene, film, sampler, integrator, ...) with a `dataset:` section (schema
// `dataset`, keys in configs/README.md). Datasets are cached by a hash of the resolved config
// and of every file the scene loads (scene files and their parents, meshes, MTL files, glTF
// buffers, textures, environment maps); the job also measures the ground truth's noise
// ceiling: the PSNR between two independent renders (different sampler seeds) of the first
// test view.
#pragma once

#include <filesystem>
#include <optional>
#include <string>

#include "core/base/json.h"
#include "core/config/config.h"
#include "core/experiment/job_kind.h"
#include "core/render/aov.h"
#include "core/render/render_job.h"
#include "datasets/views/camera_paths.h"

namespace nrlab::datasets {

/// One split of a dataset: its name, number of views and camera path.
struct DatasetSplit {
  std::string name;
  int count = 0;
  CameraPath path;
};

/// The `dataset:` section of a dataset config.
struct DatasetOptions {
  std::string name;
  std::vector<DatasetSplit> splits;
  float fov_x_deg = 40.f;
  bool alpha = true;
  bool exr = true;
  std::vector<Aov> aovs;
  bool noise_ceiling = true;
  std::filesystem::path cache = "runs/datasets";
  std::vector<float> background{1.f, 1.f, 1.f};
};

/// A dataset config read and validated: the render setup (scene loaded), the dataset section,
/// the cache key and the folder the dataset belongs in. Reading renders and writes nothing.
struct DatasetJob {
  RenderSetup setup;
  DatasetOptions options;
  std::string hash;           ///< the cache key (16 hex digits)
  std::filesystem::path dir;  ///< the dataset folder (absolute)

  /// dataset.json of the folder when it holds this dataset (same hash), else nothing.
  /// InputError when an explicit --out folder holds another dataset.
  std::optional<Json> cached(bool explicit_out) const;
};

/// Reads every key of a dataset config (ConfigError / InputError for bad input) and computes
/// where its dataset belongs: `out` when given, else the cache folder NAME-HASH.
DatasetJob read_dataset_job(const Config& cfg, const std::filesystem::path& out,
                            const std::string& name);

/// Checks a dataset config as read_dataset_job() does, without rendering or writing anything.
void check_dataset_config(const Config& cfg);

/// Adds the job kind "dataset" (what sweeps and reports read about this job: a render config,
/// the views' render time, the noise ceiling's PSNR as the metric, the sampler's seed, spp and
/// views, check_dataset_config()).
void register_dataset_job_kind(JobKindRegistry& registry);

struct DatasetJobResult {
  std::filesystem::path dir;  ///< the dataset folder
  bool cached = false;        ///< it existed already (nothing was rendered)
  Json info;                  ///< dataset.json
};

/// Renders (or finds in the cache) the dataset of `cfg`. `out` replaces the cache location:
/// the dataset goes exactly there. The folder is assembled under a temporary name and renamed
/// when complete. ConfigError / InputError for bad input, before anything is rendered.
DatasetJobResult run_dataset_job(const Config& cfg, const std::filesystem::path& out,
                                 const std::string& name);

/// The folder of the dataset of `cfg` if the cache holds it (nothing is rendered), else
/// nothing.
std::optional<std::filesystem::path> find_cached_dataset(const Config& cfg, const std::string& name);

}  // namespace nrlab::datasets
