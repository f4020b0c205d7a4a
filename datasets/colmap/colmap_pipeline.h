// `nrlab colmap IMAGES --out DATASET`: a folder of photos becomes a posed dataset. Runs COLMAP
// (feature_extractor, a matcher, mapper, image_undistorter to PINHOLE) with the CPU options
// under the names the installed COLMAP understands (read from its own --help), keeps the
// largest model when the mapper splits the set, and writes the framework's multi-view format:
// transforms_{train,test}.json and transforms.json (instant-ngp) in a normalized frame, the
// undistorted images, the sparse points as PLY, and every COLMAP log.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include <optional>

#include "datasets/colmap/pose_alignment.h"
#include "datasets/formats/colmap_model.h"

namespace nrlab::datasets {

struct ColmapPipelineOptions {
  std::filesystem::path images;  ///< the photos (a folder; COLMAP also reads its subfolders)
  std::filesystem::path out;     ///< the dataset folder written
  /// "exhaustive" (every pair: sets up to a few hundred images) or "sequential" (video frames:
  /// each image against its neighbours in file-name order).
  std::string matcher = "exhaustive";
  /// COLMAP's camera model for the photos (SIMPLE_RADIAL is COLMAP's default; PINHOLE for
  /// images known to be undistorted, such as renders).
  std::string camera_model = "SIMPLE_RADIAL";
  bool single_camera = true;  ///< one camera (intrinsics) shared by every photo
  int test_every = 8;         ///< every Nth registered image (in name order) is a test view; 0: none
  /// The true cameras of the photos (a dataset folder in the Blender format whose train split
  /// names the same image files), for the synthetic check: COLMAP's poses are aligned to them
  /// and compared, every registered image is a train view, and the test views are the
  /// reference's test split moved into the dataset's frame (images copied to reference_test/).
  std::filesystem::path reference;
  std::string colmap = "colmap";  ///< the COLMAP executable
  int threads = 0;            ///< COLMAP's threads (0: all)
  bool progress = true;
};

struct ColmapStage {
  std::string name;  ///< "feature_extractor", "exhaustive_matcher", ...
  double seconds = 0;
  std::filesystem::path log;
};

struct ColmapPipelineResult {
  std::string colmap_version;  ///< "3.8"
  int total_images = 0;        ///< photos in the folder
  int registered_images = 0;   ///< in the model kept
  int models = 0;              ///< models the mapper wrote (more than one: the set split)
  size_t points = 0;
  std::vector<ColmapStage> stages;
  SceneNormalization normalization;
  std::filesystem::path dataset;
  std::vector<std::string> warnings;
  std::optional<PoseComparison> reference;  ///< with options.reference
};

/// Runs the whole pipeline. InputError (exit code 2) with what to try for: a missing or empty
/// image folder, COLMAP not installed, a stage that fails (its log named), no model ("No good
/// initial image pair": more overlap, exhaustive matching, more texture). The dataset appears
/// complete or not at all (assembled under a temporary name, then renamed); an existing `out`
/// is replaced only when it holds an earlier `nrlab colmap` dataset.
ColmapPipelineResult run_colmap_pipeline(const ColmapPipelineOptions& options);

/// The dataset files from a pinhole model (COLMAP's image_undistorter output) whose images are
/// `image_dir`/NAME: transforms_train.json, transforms_test.json (every `test_every`th image
/// in name order; none when 0, and then no test file), transforms.json with every image,
/// points3D.ply, all in the frame `n` maps to (p_box = scale (p - centre)). File paths in the
/// JSON files are relative to `out`: `image_dir` must lie inside it.
void write_colmap_dataset(const ColmapModel& model, const std::filesystem::path& image_dir,
                          const std::filesystem::path& out, const SceneNormalization& n,
                          int test_every);

/// The version COLMAP prints in `colmap -h` ("COLMAP 3.8 -- ..."): "3.8"; empty if not found.
std::string parse_colmap_version(const std::string& help_text);

}  // namespace nrlab::datasets
