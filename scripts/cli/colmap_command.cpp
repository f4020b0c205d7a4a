// nrlab colmap IMAGES --out DATASET: photos -> COLMAP -> a posed dataset (datasets/colmap/).
#include <cstdio>

#include "core/base/error.h"
#include "core/base/format.h"
#include "datasets/colmap/colmap_pipeline.h"
#include "scripts/cli/cli.h"

namespace nrlab::cli {

namespace {

int run_colmap(const Args& args) {
  datasets::ColmapPipelineOptions o;
  if (auto m = args.option("matcher")) o.matcher = *m;
  if (auto m = args.option("camera-model")) o.camera_model = *m;
  if (auto c = args.option("colmap")) o.colmap = *c;
  if (auto r = args.option("reference")) o.reference = *r;
  if (auto t = args.option("test-every")) {
    try {
      size_t used = 0;
      o.test_every = std::stoi(*t, &used);
      if (used != t->size() || o.test_every < 0) throw std::invalid_argument("");
    } catch (const std::exception&) {
      throw ConfigError({"--test-every"}, "", format("'{}' is not a count >= 0", *t));
    }
  }
  o.single_camera = !args.flag("multiple-cameras");
  if (args.threads) o.threads = *args.threads;
  args.check_options_used();
  if (args.positionals.size() != 1 || !args.overrides.empty())
    throw ConfigError({"command line"}, "", "usage: nrlab colmap IMAGES_DIR --out DATASET (see nrlab colmap --help)");
  o.images = args.positionals[0];
  o.out = args.out;
  const datasets::ColmapPipelineResult r = datasets::run_colmap_pipeline(o);
  std::printf("dataset  %s\n", r.dataset.string().c_str());
  std::printf("  COLMAP %s: registered %d of %d images (%.0f%%), %zu points, %d model%s\n",
              r.colmap_version.c_str(), r.registered_images, r.total_images,
              100.0 * r.registered_images / r.total_images, r.points, r.models, r.models == 1 ? "" : "s");
  for (const auto& s : r.stages) std::printf("  %-20s %8.1f s   %s\n", s.name.c_str(), s.seconds, s.log.string().c_str());
  std::printf("  normalized: centre from the %s, camera radius %.3f\n", r.normalization.centre_from.c_str(),
              r.normalization.camera_radius);
  if (r.reference) {
    const datasets::PoseComparison& c = *r.reference;
    std::printf("  against the reference (%d cameras): position RMS %.3f%% of the camera radius, rotation "
                "error %.3f deg mean (%.3f max), focal error %.3f%%\n",
                c.matched, 100 * c.position_rms_fraction, c.rotation_error_mean_deg, c.rotation_error_max_deg,
                c.focal_error_mean_percent);
  }
  for (const auto& w : r.warnings) std::printf("  warning: %s\n", w.c_str());
  return 0;
}

}  // namespace

void register_colmap_command(CommandRegistry& r) {
  r.add("colmap", "photos to a posed dataset with COLMAP", [] {
    Command c;
    c.summary = "run COLMAP on a folder of photos and write a posed dataset";
    c.value_options = {"matcher", "camera-model", "colmap", "test-every", "reference"};
    c.usage =
        "Usage: nrlab colmap IMAGES_DIR --out DATASET [--matcher exhaustive|sequential]\n"
        "                    [--camera-model MODEL] [--multiple-cameras] [--test-every N]\n"
        "                    [--reference DATASET] [--threads N] [--colmap PATH]\n\n"
        "Runs COLMAP on the photos in IMAGES_DIR (.jpg, .png, .tif, .bmp) on the CPU:\n"
        "feature_extractor, a matcher, mapper and image_undistorter (to PINHOLE), with the option\n"
        "names the installed COLMAP lists in its --help (SiftExtraction.* up to 3.12,\n"
        "FeatureExtraction.* from 3.13), and writes DATASET in nrlab's multi-view format:\n"
        "  transforms_train.json, transforms_test.json   every Nth image in name order is a\n"
        "                                    test view (--test-every, default 8; 0: none)\n"
        "  transforms.json                   every registered image (instant-ngp)\n"
        "  images/                           the undistorted images\n"
        "  points3D.ply                      COLMAP's sparse points\n"
        "  colmap.json                       registered / total, time per stage, normalization\n"
        "  colmap/                           COLMAP's database, models and logs (logs/*.log)\n"
        "Poses are normalized: centred where the cameras' optical axes meet (or on the points'\n"
        "median for forward-facing captures), scaled so that 90% of the points lie in the unit\n"
        "sphere. When the mapper splits the set, the largest model is kept; fewer than 80%\n"
        "registered is a warning. A failed run leaves its logs in DATASET.failed/.\n"
        "  --matcher M         exhaustive (default; sets up to a few hundred photos) or\n"
        "                      sequential (video frames, in file-name order)\n"
        "  --camera-model M    SIMPLE_RADIAL (default), RADIAL, OPENCV, PINHOLE (undistorted\n"
        "                      images, e.g. renders) or SIMPLE_PINHOLE\n"
        "  --multiple-cameras  one camera per photo instead of one shared camera\n"
        "  --colmap PATH       the COLMAP executable (default: colmap on PATH)\n"
        "  --reference DIR     the photos' true cameras (a dataset `nrlab dataset` rendered, its\n"
        "                      train split naming the same files): COLMAP's poses are aligned to\n"
        "                      them (Umeyama) and the position, rotation and focal errors\n"
        "                      reported; every registered image trains, and the test split is\n"
        "                      the reference's test views moved into the dataset's frame\n"
        "Then: nrlab train configs/methods/nerf_colmap.yaml data.path=DATASET\n";
    c.run = run_colmap;
    return c;
  });
}

}  // namespace nrlab::cli
