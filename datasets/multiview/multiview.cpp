#include "datasets/multiview/multiview.h"

#include <mutex>
#include <set>

#include "core/base/error.h"
#include "core/base/format.h"
#include "datasets/formats/colmap_dataset.h"
#include "datasets/generate/dataset_job.h"

namespace nrlab::datasets {

namespace fs = std::filesystem;

std::string MultiViewData::description() const {
  const Intrinsics& k = train.frames.front().intrinsics;
  return format("{} ({} train / {} {} views, {}x{})", root.filename().string(), train.frames.size(),
                eval.frames.size(), eval.split, k.width, k.height);
}

Ray frame_ray(const DatasetFrame& f, float x, float y) {
  const Intrinsics& k = f.intrinsics;
  // Image rows go down, the camera's y axis up.
  const Vec3f dc(static_cast<float>((x - k.cx) / k.fx), static_cast<float>(-(y - k.cy) / k.fy), -1.f);
  return Ray{f.world_from_camera.point(Vec3f(0.f)), normalize(f.world_from_camera.vector(dc))};
}

namespace {

/// A dataset config as `nrlab dataset` reads it.
Config load_dataset_config(const fs::path& file) {
  return Config::load(file, "render");
}

/// check_dataset_config() once per distinct dataset config in a process: the 50 runs of a
/// sweep that share a dataset check it once (loading its scene can take a second: procedural
/// textures are generated). The key is the config's resolved text, parents included.
void check_dataset_config_once(const fs::path& file) {
  static std::mutex mutex;
  static std::set<std::string> checked;
  Config cfg = load_dataset_config(file);
  const std::string key = fs::absolute(file).lexically_normal().string() + "\n" + cfg.to_yaml();
  {
    std::lock_guard<std::mutex> lock(mutex);
    if (checked.count(key)) return;
  }
  check_dataset_config(cfg);
  std::lock_guard<std::mutex> lock(mutex);
  checked.insert(key);
}

/// One split of a dataset folder: transforms_SPLIT.json or transforms.json (Blender /
/// instant-ngp, what `nrlab dataset` and `nrlab colmap` write) where there is one, else a
/// COLMAP folder (images/ and sparse/, as image_undistorter and 3DGS's convert.py leave it).
MultiViewSplit load_split(const fs::path& root, const std::string& split, const LoadOptions& o) {
  const bool blender = fs::is_regular_file(root) || fs::exists(root / ("transforms_" + split + ".json")) ||
                       fs::exists(root / "transforms.json");
  if (!blender && is_colmap_folder(root)) return load_colmap_split(root, split, o);
  return load_blender_split(root, split, o);
}

}  // namespace

MultiViewSource MultiViewSource::read(const Config& data, const std::string& eval_split) {
  MultiViewSource s;
  s.m_eval_split = eval_split;
  auto bg = data.get<std::array<float, 3>>("background", {1.f, 1.f, 1.f});
  for (float v : bg)
    if (!(v >= 0 && v <= 1)) data.fail("background", "must be an RGB colour in [0, 1]");
  s.m_load.background = Vec3f(bg[0], bg[1], bg[2]);
  const bool has_dataset = !data.get<std::string>("dataset", "").empty();
  if (data.has("path")) {
    if (has_dataset)
      data.fail("path", "give data.path or data.dataset, not both (data.dataset=\"\" clears it)");
    s.m_path = data.require_path("path");
    // The transforms of both splits, without pixels.
    LoadOptions headers = s.m_load;
    headers.load_images = false;
    load_split(s.m_path, "train", headers);
    load_split(s.m_path, eval_split, headers);
  } else if (has_dataset) {
    s.m_dataset_config = data.require_path("dataset");
    check_dataset_config_once(s.m_dataset_config);
  } else {
    data.fail("path", "give data.path (a Blender/instant-ngp or COLMAP folder) or data.dataset (a dataset config)");
  }
  return s;
}

void MultiViewSource::prepare() const {
  if (m_dataset_config.empty()) return;
  m_prepared =
      run_dataset_job(load_dataset_config(m_dataset_config), {}, m_dataset_config.stem().string()).dir;
}

fs::path MultiViewSource::folder() const {
  if (m_dataset_config.empty()) return m_path;
  if (!m_prepared.empty()) return m_prepared;
  std::optional<fs::path> dir =
      find_cached_dataset(load_dataset_config(m_dataset_config), m_dataset_config.stem().string());
  if (!dir)
    throw InputError(m_dataset_config.string(),
                     "the dataset is not rendered yet (the data provider's prepare step, or "
                     "`nrlab dataset` with this config, renders it)");
  return *dir;
}

MultiViewData MultiViewSource::load() const {
  MultiViewData d;
  d.root = folder();
  d.train = load_split(d.root, "train", m_load);
  d.eval = load_split(d.root, m_eval_split, m_load);
  return d;
}

}  // namespace nrlab::datasets
