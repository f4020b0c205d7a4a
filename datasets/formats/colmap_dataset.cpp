#include "datasets/formats/colmap_dataset.h"

#include <algorithm>

#include "core/base/error.h"
#include "core/base/format.h"
#include "datasets/formats/colmap_model.h"

namespace nrlab::datasets {

namespace fs = std::filesystem;

namespace {

constexpr size_t kTestEvery = 8;

bool has_model(const fs::path& dir) {
  return fs::exists(dir / "cameras.bin") || fs::exists(dir / "cameras.txt");
}

/// sparse/ itself or its numbered models.
std::vector<fs::path> model_folders(const fs::path& root) {
  std::vector<fs::path> out;
  const fs::path sparse = root / "sparse";
  if (!fs::is_directory(sparse)) return out;
  if (has_model(sparse)) out.push_back(sparse);
  for (const auto& e : fs::directory_iterator(sparse))
    if (e.is_directory() && has_model(e.path())) out.push_back(e.path());
  std::sort(out.begin(), out.end());
  return out;
}

}  // namespace

bool is_colmap_folder(const fs::path& root) {
  return fs::is_directory(root / "images") && !model_folders(root).empty();
}

MultiViewSplit load_colmap_split(const fs::path& root, const std::string& split, const LoadOptions& options) {
  if (split != "train" && split != "test" && split != "val" && split != "all")
    throw InputError(root.string(), format("no split '{}' in a COLMAP folder (train, test, val or all)", split));
  const std::vector<fs::path> folders = model_folders(root);
  if (folders.empty() || !fs::is_directory(root / "images"))
    throw InputError(root.string(), "not a COLMAP folder (expected images/ and a model in sparse/ or sparse/0/)");
  // The largest model (most images).
  ColmapModel model;
  for (const fs::path& f : folders) {
    ColmapModel m = read_colmap_model(f);
    if (m.images.size() > model.images.size()) model = std::move(m);
  }
  if (model.images.empty()) throw InputError(folders.front().string(), "the model has no images");
  for (const auto& [id, c] : model.cameras)
    if (c.has_distortion())
      throw InputError((model.folder / (model.binary ? "cameras.bin" : "cameras.txt")).string(),
                       format("camera {} is {} with distortion: nrlab trains on pinhole images; "
                              "undistort them first (`nrlab colmap`, or `colmap image_undistorter`)",
                              id, colmap_model_name(static_cast<int>(c.model))));
  const SceneNormalization n = normalize_scene(model);
  const std::vector<const ColmapImage*> images = images_by_name(model);
  MultiViewSplit out;
  out.transforms = model.folder;
  out.split = split;
  out.background = options.background;
  for (size_t i = 0; i < images.size(); ++i) {
    const bool is_test = held_out(i, images.size(), kTestEvery);
    if ((split == "train" && is_test) || ((split == "test" || split == "val") && !is_test)) continue;
    const ColmapImage& im = *images[i];
    const std::string where = format("{}: image {} ('{}')", model.folder.string(), im.id, im.name);
    DatasetFrame f;
    f.image_path = (root / "images" / im.name).lexically_normal();
    if (!fs::is_regular_file(f.image_path))
      throw InputError(where, format("image '{}' not found", f.image_path.string()));
    f.intrinsics = model.cameras.at(im.camera_id).pinhole();
    f.world_from_camera = normalized_world_from_camera(im, n);
    if (options.load_images) {
      load_frame_pixels(f, options, f.intrinsics.width, f.intrinsics.height, where);
      if (!f.alpha.empty()) out.has_alpha = true;
    }
    out.frames.push_back(std::move(f));
  }
  if (out.frames.empty())
    throw InputError(model.folder.string(), format("no images in split '{}' ({} images in the model)", split,
                                                   images.size()));
  return out;
}

}  // namespace nrlab::datasets
