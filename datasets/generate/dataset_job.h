// `nrlab dataset CONFIG`: renders the train, val and test views of a scene with the path
// tracer into the Blender / instant-ngp format (transforms_{train,val,test}.json, sRGB PNG with
// optional alpha from coverage), plus linear EXR and depth and normal AOVs. A dataset config is
// a render config (scene, film, sampler, integrator, ...) with a `dataset:` section (schema
// `dataset`, keys in configs/README.md). Datasets are cached by a hash of the scene and the
// resolved config; the job also measures the ground truth's noise ceiling: the PSNR between two
// independent renders (different sampler seeds) of the first test view.
#pragma once

#include <filesystem>
#include <string>

#include "core/base/json.h"
#include "core/config/config.h"

namespace nrlab::datasets {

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

}  // namespace nrlab::datasets
