#include "datasets/colmap/colmap_pipeline.h"

#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <functional>
#include <optional>

#include "core/base/check.h"
#include "core/base/error.h"
#include "core/base/format.h"
#include "core/base/fs.h"
#include "core/base/json.h"
#include "core/base/log.h"
#include "core/base/process.h"
#include "core/base/progress.h"
#include "core/base/stats.h"
#include "core/run/run_dir.h"

namespace nrlab::datasets {

namespace fs = std::filesystem;

namespace {

/// What marks a folder as this command's output (an existing one is replaced, nothing else).
constexpr const char* kMarker = "colmap.json";

bool is_image_file(const fs::path& p) {
  std::string ext = p.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  return ext == ".jpg" || ext == ".jpeg" || ext == ".png" || ext == ".tif" || ext == ".tiff" ||
         ext == ".bmp";
}

/// The option names this COLMAP build understands, read from a command's --help.
struct OptionNames {
  std::string extraction_gpu, extraction_threads, matching_gpu, matching_threads;
};

/// The first of `candidates` that `help` lists as an option, or empty.
std::string first_listed(const std::string& help, std::initializer_list<const char*> candidates) {
  for (const char* c : candidates)
    if (help.find(format("--{} ", c)) != std::string::npos) return c;
  return "";
}

/// Runs COLMAP stages in one workspace: logs, timing, progress, errors naming the log.
class Runner {
 public:
  Runner(const ColmapPipelineOptions& o, fs::path logs) : m_o(o), m_logs(std::move(logs)) {
    fs::create_directories(m_logs);
  }

  /// `colmap COMMAND --help`, kept for option detection.
  std::string help(const std::string& command) {
    ProcessOptions po;
    po.keep_output = true;
    po.env = env();
    std::vector<std::string> argv = {m_o.colmap};
    if (!command.empty()) argv.push_back(command);
    argv.push_back("-h");
    ProcessResult r = run_process(argv, po);
    if (!r.started)
      throw InputError(m_o.colmap, "COLMAP is not installed or not on PATH (Debian: apt-get install "
                                   "colmap; scripts/install-deps.sh installs it)");
    return r.output;
  }

  /// Runs one stage; `progress(line)` returns the units done so far when a line reports them.
  ColmapStage run(const std::string& command, const std::vector<std::string>& args, int64_t total,
                  const std::string& unit,
                  const std::function<std::optional<int64_t>(const std::string&)>& progress) {
    ColmapStage st;
    st.name = command;
    st.log = m_logs / (command + ".log");
    std::vector<std::string> argv = {m_o.colmap, command};
    argv.insert(argv.end(), args.begin(), args.end());
    log_info("colmap: {}", command_line(argv));
    ProgressBar bar(command, std::max<int64_t>(total, 1), unit,
                    m_o.progress ? ProgressBar::Mode::Auto : ProgressBar::Mode::Silent);
    ProcessOptions po;
    po.log = st.log;
    po.env = env();
    po.on_line = [&](const std::string& line) {
      if (auto done = progress(line)) {
        const int64_t d = std::min<int64_t>(*done, total);
        if (d > bar.completed()) bar.update(d - bar.completed());
      }
    };
    Stopwatch watch;
    const ProcessResult r = run_process(argv, po);
    st.seconds = watch.seconds();
    bar.done();
    if (r.exit_code != 0 && command != "mapper")  // the mapper's failures are read from its log
      throw InputError(st.log.string(),
                       format("colmap {} failed with exit code {}; its output is in this log ({})",
                              command, r.exit_code, last_lines(st.log)));
    m_last_exit = r.exit_code;
    return st;
  }
  int last_exit() const { return m_last_exit; }

  static std::string last_lines(const fs::path& log) {
    std::vector<std::string> lines;
    for (const auto& l : split_lines(read_file(log)))
      if (!l.empty()) lines.push_back(l);
    std::string out;
    for (size_t i = lines.size() > 3 ? lines.size() - 3 : 0; i < lines.size(); ++i)
      out += (out.empty() ? "" : " | ") + lines[i];
    return out.empty() ? "no output" : "last lines: " + out;
  }

 private:
  static std::vector<std::string> split_lines(const std::string& s) {
    std::vector<std::string> out;
    size_t b = 0;
    for (size_t i = 0; i <= s.size(); ++i)
      if (i == s.size() || s[i] == '\n' || s[i] == '\r') {
        out.push_back(s.substr(b, i - b));
        b = i + 1;
      }
    return out;
  }
  std::vector<std::pair<std::string, std::string>> env() const {
    // COLMAP links Qt: without a display it aborts unless told to draw offscreen.
    return {{"QT_QPA_PLATFORM", "offscreen"}};
  }

  const ColmapPipelineOptions& m_o;
  fs::path m_logs;
  int m_last_exit = 0;
};

std::optional<int64_t> bracket_count(const std::string& line, const char* prefix) {
  // "PREFIX [i/N]" -> i
  const size_t p = line.find(prefix);
  if (p == std::string::npos) return std::nullopt;
  int i = 0, n = 0;
  if (std::sscanf(line.c_str() + p + std::strlen(prefix), " [%d/%d", &i, &n) == 2) return i;
  return std::nullopt;
}

Json vec_json(const Eigen::Vector3d& v) { return Json(Json::Array{v.x(), v.y(), v.z()}); }

/// `frames` moved by `sim` into JSON files `jsons` (Blender format, per-frame intrinsics), their
/// images copied into `image_dir` (file paths relative to each JSON file's folder).
void write_moved_frames(const std::vector<DatasetFrame>& frames, const Similarity& sim,
                        const fs::path& image_dir, const std::vector<fs::path>& jsons) {
  fs::create_directories(image_dir);
  for (const DatasetFrame& f : frames)
    fs::copy_file(f.image_path, image_dir / f.image_path.filename(), fs::copy_options::overwrite_existing);
  for (const fs::path& json : jsons) {
    fs::create_directories(json.parent_path());
    Json list = Json::array();
    for (const DatasetFrame& f : frames)
      list.push_back(frame_json(fs::relative(image_dir / f.image_path.filename(), json.parent_path()).generic_string(),
                                sim.apply(f.world_from_camera), f.intrinsics));
    Json t = Json::object();
    t.set("frames", list);
    write_file_atomic(json, t.dump(2) + "\n");
  }
}

/// The synthetic check: `dir`'s train frames (every registered image) against the reference's
/// train split; the reference's test views moved into `dir`'s frame as its test split.
PoseComparison compare_with_reference(const fs::path& reference, const fs::path& dir) {
  LoadOptions lo;
  lo.load_images = false;
  const MultiViewSplit est = load_blender_split(dir, "train", lo);
  const MultiViewSplit ref_train = load_blender_split(reference, "train", lo);
  PoseComparison c = compare_poses(est.frames, ref_train.frames);
  log_info("colmap: against {}: {} cameras matched; position RMS {:.3g} ({:.3f}% of the camera "
           "radius {:.3g}), rotation error {:.3f} deg mean, {:.3f} max, focal error {:.3f}%",
           reference.string(), c.matched, c.position_rms, 100 * c.position_rms_fraction,
           c.camera_radius, c.rotation_error_mean_deg, c.rotation_error_max_deg,
           c.focal_error_mean_percent);
  const MultiViewSplit ref_test = load_blender_split(reference, "test", lo);
  const Similarity dataset_from_reference = c.reference_from_estimate.inverse();
  // The test views of both datasets below: the true test cameras in this dataset's frame.
  // The same scene on true poses in the same frame (dir/reference): training on it and on
  // COLMAP's poses differs in the training cameras only, with the same box and test views.
  write_moved_frames(ref_test.frames, dataset_from_reference, dir / "reference_test",
                     {dir / "transforms_test.json", dir / "transforms_val.json",
                      dir / "reference" / "transforms_test.json", dir / "reference" / "transforms_val.json"});
  write_moved_frames(ref_train.frames, dataset_from_reference, dir / "reference" / "train",
                     {dir / "reference" / "transforms_train.json"});
  return c;
}

}  // namespace

std::string parse_colmap_version(const std::string& help_text) {
  const size_t p = help_text.find("COLMAP ");
  if (p == std::string::npos) return "";
  size_t e = p + 7;
  while (e < help_text.size() && (std::isdigit(static_cast<unsigned char>(help_text[e])) || help_text[e] == '.'))
    ++e;
  std::string v = help_text.substr(p + 7, e - p - 7);
  while (!v.empty() && v.back() == '.') v.pop_back();
  return v;
}

void write_colmap_dataset(const ColmapModel& model, const fs::path& image_dir, const fs::path& out,
                          const SceneNormalization& n, int test_every) {
  const fs::path rel = fs::relative(image_dir, out);
  NR_CHECK_MSG(!rel.empty() && *rel.begin() != "..", "write_colmap_dataset: {} is not inside {}",
               image_dir.string(), out.string());
  const std::vector<const ColmapImage*> images = images_by_name(model);
  Json all = Json::array(), train = Json::array(), test = Json::array();
  for (size_t i = 0; i < images.size(); ++i) {
    const ColmapImage& im = *images[i];
    Json f = frame_json((rel / im.name).generic_string(), normalized_world_from_camera(im, n),
                        model.cameras.at(im.camera_id).pinhole());
    f.set("colmap_image_id", im.id);
    all.push_back(f);
    (held_out(i, images.size(), static_cast<size_t>(test_every)) ? test : train).push_back(f);
  }
  auto write = [&](const char* name, const Json& frames) {
    Json t = Json::object();
    t.set("frames", frames);
    write_file_atomic(out / name, t.dump(2) + "\n");
  };
  write("transforms.json", all);
  write("transforms_train.json", train);
  if (!test.as_array().empty()) {
    write("transforms_test.json", test);
    write("transforms_val.json", test);  // no separate validation views: the test views
  }
  // The sparse points in the same frame (Gaussian splatting starts from them).
  std::string ply = format(
      "ply\nformat ascii 1.0\ncomment nrlab colmap: COLMAP's sparse points, normalized frame\n"
      "element vertex {}\nproperty float x\nproperty float y\nproperty float z\n"
      "property uchar red\nproperty uchar green\nproperty uchar blue\nend_header\n",
      model.points.size());
  for (const auto& [id, p] : model.points) {
    const Eigen::Vector3d q = n.scale * (p.xyz - n.centre);
    ply += format("{:.7g} {:.7g} {:.7g} {} {} {}\n", q.x(), q.y(), q.z(), int(p.rgb[0]), int(p.rgb[1]),
                  int(p.rgb[2]));
  }
  write_file_atomic(out / "points3D.ply", ply);
}

ColmapPipelineResult run_colmap_pipeline(const ColmapPipelineOptions& o) {
  Stopwatch wall;
  ColmapPipelineResult res;
  // --- Inputs ------------------------------------------------------------------------------
  if (!fs::is_directory(o.images))
    throw InputError(o.images.string(), "not a folder of images");
  std::vector<fs::path> photos;
  // Subfolders too: COLMAP's image reader walks them (names then include the subfolder).
  for (const auto& e : fs::recursive_directory_iterator(o.images))
    if (e.is_regular_file() && is_image_file(e.path())) photos.push_back(e.path());
  res.total_images = static_cast<int>(photos.size());
  if (photos.size() < 2)
    throw InputError(o.images.string(), format("{} images (.jpg, .png, .tif, .bmp) here; structure "
                                               "from motion needs at least 2, better dozens",
                                               photos.size()));
  if (o.matcher != "exhaustive" && o.matcher != "sequential")
    throw ConfigError({"--matcher"}, "", format("matcher '{}': expected exhaustive or sequential", o.matcher));
  const std::string model_name = o.camera_model;
  const char* supported[] = {"SIMPLE_PINHOLE", "PINHOLE", "SIMPLE_RADIAL", "RADIAL", "OPENCV"};
  if (std::find(std::begin(supported), std::end(supported), model_name) == std::end(supported))
    throw ConfigError({"--camera-model"}, "",
                      format("camera model '{}': expected SIMPLE_PINHOLE, PINHOLE, SIMPLE_RADIAL, "
                             "RADIAL or OPENCV",
                             model_name));
  if (o.test_every == 1 || o.test_every < 0)
    throw ConfigError({"--test-every"}, "",
                      format("--test-every {}: 0 (no test views) or 2 and more (1 leaves nothing to train on)",
                             o.test_every));
  if (o.out.empty()) throw ConfigError({"--out"}, "", "nrlab colmap needs --out DATASET");
  if (fs::exists(o.out) && !fs::exists(o.out / kMarker))
    throw InputError(o.out.string(), format("exists and is not an `nrlab colmap` dataset (no {}): "
                                            "choose another --out or remove it",
                                            kMarker));
  // Everything is assembled here and renamed at the end.
  const fs::path out_abs = fs::absolute(o.out).lexically_normal();
  const fs::path tmp = out_abs.parent_path() / format(".{}.tmp-{}", out_abs.filename().string(), getpid());
  std::error_code ec;
  fs::remove_all(tmp, ec);
  fs::create_directories(tmp);
  try {
    const fs::path ws = tmp / "colmap";
    Runner run(o, ws / "logs");
    // --- Which COLMAP, which option names ----------------------------------------------------
    res.colmap_version = parse_colmap_version(run.help(""));
    const std::string fe_help = run.help("feature_extractor");
    const std::string match_cmd = o.matcher + "_matcher";
    const std::string match_help = run.help(match_cmd);
    OptionNames names;
    names.extraction_gpu = first_listed(fe_help, {"SiftExtraction.use_gpu", "FeatureExtraction.use_gpu"});
    names.extraction_threads = first_listed(fe_help, {"SiftExtraction.num_threads", "FeatureExtraction.num_threads"});
    names.matching_gpu = first_listed(match_help, {"SiftMatching.use_gpu", "FeatureMatching.use_gpu"});
    names.matching_threads = first_listed(match_help, {"SiftMatching.num_threads", "FeatureMatching.num_threads"});
    log_info("colmap: COLMAP {} ({}); CPU options {} and {}", res.colmap_version.empty() ? "(version unknown)" : res.colmap_version,
             o.colmap, names.extraction_gpu.empty() ? "(no GPU option)" : names.extraction_gpu,
             names.matching_gpu.empty() ? "(no GPU option)" : names.matching_gpu);
    const std::string threads = std::to_string(o.threads > 0 ? o.threads : -1);
    const fs::path db = ws / "database.db";
    const std::string n_photos = std::to_string(photos.size());

    // --- 1. Features ---------------------------------------------------------------------------
    std::vector<std::string> fe = {"--database_path", db.string(), "--image_path", o.images.string(),
                                   "--ImageReader.camera_model", model_name,
                                   "--ImageReader.single_camera", o.single_camera ? "1" : "0"};
    if (!names.extraction_gpu.empty()) fe.insert(fe.end(), {"--" + names.extraction_gpu, "0"});
    if (!names.extraction_threads.empty()) fe.insert(fe.end(), {"--" + names.extraction_threads, threads});
    res.stages.push_back(run.run("feature_extractor", fe, res.total_images, "images",
                                 [](const std::string& l) { return bracket_count(l, "Processed file"); }));

    // --- 2. Matches ----------------------------------------------------------------------------
    std::vector<std::string> mt = {"--database_path", db.string()};
    if (!names.matching_gpu.empty()) mt.insert(mt.end(), {"--" + names.matching_gpu, "0"});
    if (!names.matching_threads.empty()) mt.insert(mt.end(), {"--" + names.matching_threads, threads});
    if (o.matcher == "exhaustive") {
      // Blocks of 50 images (COLMAP's default block size): "Matching block [i/N, j/N]".
      const int64_t nb = (res.total_images + 49) / 50;
      int64_t done = 0;
      res.stages.push_back(run.run(match_cmd, mt, nb * nb, "blocks", [&](const std::string& l) -> std::optional<int64_t> {
        if (l.find("Matching block [") == std::string::npos) return std::nullopt;
        return ++done;
      }));
    } else {
      res.stages.push_back(run.run(match_cmd, mt, res.total_images, "images",
                                   [](const std::string& l) { return bracket_count(l, "Matching image"); }));
    }

    // --- 3. Mapping ----------------------------------------------------------------------------
    const fs::path sparse = ws / "sparse";
    fs::create_directories(sparse);
    std::vector<std::string> mp = {"--database_path", db.string(), "--image_path", o.images.string(),
                                   "--output_path", sparse.string()};
    if (o.threads > 0) mp.insert(mp.end(), {"--Mapper.num_threads", threads});
    int64_t registered_so_far = 0;
    res.stages.push_back(run.run("mapper", mp, res.total_images, "images registered",
                                 [&](const std::string& l) -> std::optional<int64_t> {
                                   if (l.find("Initializing with image pair") != std::string::npos) return registered_so_far = 2;
                                   if (l.rfind("Registering image #", 0) == 0) return ++registered_so_far;
                                   return std::nullopt;
                                 }));
    const fs::path mapper_log = res.stages.back().log;
    // The largest model (the mapper writes sparse/0, sparse/1, ... when the set splits).
    fs::path best;
    size_t best_images = 0;
    for (const auto& e : fs::directory_iterator(sparse)) {
      if (!fs::exists(e.path() / "cameras.bin")) continue;
      ++res.models;
      const ColmapModel m = read_colmap_model(e.path());
      if (m.images.size() > best_images) {
        best_images = m.images.size();
        best = e.path();
      }
    }
    if (best.empty()) {
      const std::string text = read_file(mapper_log);
      if (text.find("No good initial image pair") != std::string::npos)
        throw InputError(mapper_log.string(),
                         "COLMAP found no good initial image pair: no two photos share enough "
                         "matched features. Try photos with more overlap (each scene point in "
                         "3 or more photos, neighbouring views 10-20 degrees apart), more texture "
                         "(plain walls and repeating patterns do not match), --matcher exhaustive "
                         "for unordered photos, or --camera-model PINHOLE for undistorted images");
      throw InputError(mapper_log.string(), format("colmap mapper wrote no model (exit code {}; {})",
                                                   run.last_exit(), Runner::last_lines(mapper_log)));
    }
    res.registered_images = static_cast<int>(best_images);
    const double fraction = double(res.registered_images) / res.total_images;
    log_info("colmap: registered {} of {} images ({:.0f}%) in the largest of {} model{}", res.registered_images,
             res.total_images, 100 * fraction, res.models, res.models == 1 ? "" : "s");
    if (fraction < 0.8) {
      res.warnings.push_back(format(
          "only {} of {} images ({:.0f}%) registered{}: the others are not in the dataset; more "
          "overlap between photos or --matcher exhaustive may register them",
          res.registered_images, res.total_images, 100 * fraction,
          res.models > 1 ? format(" (the mapper split the set into {} models; the largest is kept)", res.models) : ""));
      log_warn("colmap: {}", res.warnings.back());
    }

    // --- 4. Undistortion to PINHOLE --------------------------------------------------------------
    const fs::path undistorted = ws / "undistorted";
    res.stages.push_back(run.run("image_undistorter",
                                 {"--image_path", o.images.string(), "--input_path", best.string(),
                                  "--output_path", undistorted.string(), "--output_type", "COLMAP"},
                                 res.registered_images, "images",
                                 [](const std::string& l) { return bracket_count(l, "Undistorting image"); }));
    const ColmapModel model = read_colmap_model(undistorted / "sparse");
    res.points = model.points.size();
    // The undistorted images become the dataset's images/ (COLMAP's workspace keeps the rest).
    fs::rename(undistorted / "images", tmp / "images");

    // --- 5. The dataset ----------------------------------------------------------------------
    res.normalization = normalize_scene(model);
    write_colmap_dataset(model, tmp / "images", tmp, res.normalization, o.reference.empty() ? o.test_every : 0);
    if (!o.reference.empty()) res.reference = compare_with_reference(o.reference, tmp);
    Json info = Json::object();
    info.set("colmap_version", res.colmap_version);
    info.set("images", o.images.string());
    info.set("matcher", o.matcher);
    info.set("camera_model", model_name);
    info.set("single_camera", o.single_camera);
    info.set("total_images", res.total_images);
    info.set("registered_images", res.registered_images);
    info.set("models", res.models);
    info.set("model_kept", best.filename().string());
    info.set("points", static_cast<int64_t>(res.points));
    info.set("test_every", o.test_every);
    Json stages = Json::array();
    for (const ColmapStage& s : res.stages) {
      Json j = Json::object();
      j.set("name", s.name);
      j.set("seconds", s.seconds);
      j.set("log", fs::relative(s.log, tmp).generic_string());
      stages.push_back(j);
    }
    info.set("stages", stages);
    Json norm = Json::object();
    norm.set("centre", vec_json(res.normalization.centre));
    norm.set("scale", res.normalization.scale);
    norm.set("centre_from", res.normalization.centre_from);
    norm.set("camera_radius", res.normalization.camera_radius);
    norm.set("note", "p_dataset = scale * (p_colmap - centre)");
    info.set("normalization", norm);
    if (res.reference) {
      const PoseComparison& c = *res.reference;
      Json r = Json::object();
      r.set("path", o.reference.string());
      r.set("matched", c.matched);
      r.set("camera_radius", c.camera_radius);
      r.set("position_rms", c.position_rms);
      r.set("position_rms_percent_of_radius", 100 * c.position_rms_fraction);
      r.set("rotation_error_mean_deg", c.rotation_error_mean_deg);
      r.set("rotation_error_max_deg", c.rotation_error_max_deg);
      r.set("focal_error_mean_percent", c.focal_error_mean_percent);
      r.set("scale_reference_per_dataset", c.reference_from_estimate.scale);
      info.set("reference", r);
    }
    Json warnings = Json::array();
    for (const auto& w : res.warnings) warnings.push_back(w);
    info.set("warnings", warnings);
    info.set("wall_seconds", wall.seconds());
    info.set("provenance", provenance());
    write_file_atomic(tmp / kMarker, info.dump(2) + "\n");
  } catch (const std::exception& e) {
    // Keep COLMAP's logs for the user: the failed workspace stays under a name that says so,
    // and an error naming a log inside it names it there.
    const fs::path failed = out_abs.parent_path() / (out_abs.filename().string() + ".failed");
    fs::remove_all(failed, ec);
    fs::rename(tmp, failed, ec);
    if (ec) fs::remove_all(tmp, ec);
    if (const auto* input = dynamic_cast<const InputError*>(&e)) {
      SourceLocation where = input->where();
      if (!ec && where.file.rfind(tmp.string(), 0) == 0)
        where.file = failed.string() + where.file.substr(tmp.string().size());
      throw InputError(where, input->detail());
    }
    throw;
  }
  fs::remove_all(out_abs, ec);
  fs::rename(tmp, out_abs);
  res.dataset = out_abs;
  for (ColmapStage& s : res.stages) s.log = out_abs / fs::relative(s.log, tmp);
  return res;
}

}  // namespace nrlab::datasets
