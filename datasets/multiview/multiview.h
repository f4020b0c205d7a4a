// The multi-view data every image-based method takes (NeRF today, Gaussian splatting next):
// posed views with images, and where they come from. A method's `data` section names either a
// dataset folder that exists (data.path: the Blender / instant-ngp format, or a COLMAP folder
// of undistorted images and a sparse model) or a dataset config (data.dataset) that the path tracer renders on first use and the
// cache keeps. Reading the section checks it and touches nothing; generating the data is the
// provider's explicit step (prepare()), when a run starts; loading reads the images.
#pragma once

#include <filesystem>
#include <string>

#include "core/config/config.h"
#include "core/math/ray.h"
#include "datasets/formats/blender_dataset.h"

namespace nrlab::datasets {

/// The views a method trains on and is evaluated on.
struct MultiViewData {
  std::filesystem::path root;  ///< the dataset folder
  MultiViewSplit train;
  MultiViewSplit eval;         ///< the split named by eval.split (test by default)

  /// "NAME (100 train / 20 test views, 200x200)".
  std::string description() const;
};

/// The ray through image position (x, y) of a frame (pixels from the image's top-left corner;
/// a pixel centre is at +0.5): world-space origin at the camera, unit direction. Cameras follow
/// the OpenGL convention (x right, y up, looking down -z).
Ray frame_ray(const DatasetFrame& frame, float x, float y);

/// Where an image method's views come from (its `data` section).
class MultiViewSource {
 public:
  /// Reads data.path or data.dataset (an empty data.dataset, e.g. an override, means none)
  /// and data.background, and checks them without loading images or rendering: a folder's
  /// transforms are parsed (image headers read where the size is needed), a dataset config is
  /// checked as `nrlab dataset` would check it. `eval_split` is the split evaluated ("test",
  /// "val" or "train"). ConfigError / InputError naming the file and what is wrong.
  static MultiViewSource read(const Config& data, const std::string& eval_split);

  /// The data provider's explicit step, once when a run starts: a dataset config whose views
  /// the cache does not hold is path-traced into it (logged). Nothing for a folder.
  void prepare() const;
  /// The train and eval splits with their images (composited over the background). A dataset
  /// config must have been prepared (InputError otherwise: nothing is rendered here).
  MultiViewData load() const;

  const LoadOptions& load_options() const { return m_load; }
  const std::string& eval_split() const { return m_eval_split; }

 private:
  /// The folder that holds (or will hold) the views.
  std::filesystem::path folder() const;

  std::filesystem::path m_path;            ///< data.path
  std::filesystem::path m_dataset_config;  ///< data.dataset
  /// The folder prepare() rendered or found (so load() does not work out the cache key again).
  mutable std::filesystem::path m_prepared;
  LoadOptions m_load;
  std::string m_eval_split = "test";
};

}  // namespace nrlab::datasets
