#include "datasets/generate/dataset_job.h"

#include <cmath>
#include <cstdio>

#include <unistd.h>

#include "core/accel/embree_scene.h"
#include "core/base/error.h"
#include "core/base/format.h"
#include "core/base/fs.h"
#include "core/base/log.h"
#include "core/base/parallel.h"
#include "core/base/progress.h"
#include "core/base/stats.h"
#include "core/base/version.h"
#include "core/camera/camera.h"
#include "core/image/image_io.h"
#include "core/image/metrics.h"
#include "core/image/tonemap.h"
#include "core/lights/light.h"
#include "core/render/render_job.h"
#include "core/run/run_dir.h"
#include "core/sampling/samplers.h"
#include "core/scene/load.h"
#include "datasets/formats/blender_dataset.h"
#include "datasets/views/camera_paths.h"

namespace nrlab::datasets {

namespace fs = std::filesystem;

namespace {

CameraPath read_path(const Config& c) {
  CameraPath p;
  p.kind = read_enum(c, "type", CameraPath::Kind::Hemisphere, kCameraPathKinds);
  p.radius = c.get<float>("radius", p.radius);
  if (!(p.radius > 0)) c.fail("radius", "must be > 0");
  p.target = c.get<Vec3f>("target", p.target);
  p.up = c.get<Vec3f>("up", p.up);
  if (!(length(p.up) > 0)) c.fail("up", "must not be zero");
  p.min_elevation_deg = c.get<float>("min_elevation", p.min_elevation_deg);
  p.max_elevation_deg = c.get<float>("max_elevation", p.max_elevation_deg);
  if (!(p.min_elevation_deg >= -90 && p.min_elevation_deg <= p.max_elevation_deg &&
        p.max_elevation_deg <= 90))
    c.fail("min_elevation", "need -90 <= min_elevation <= max_elevation <= 90 degrees");
  p.spiral_turns = c.get<float>("turns", p.spiral_turns);
  p.seed = c.get<uint64_t>("seed", 0);
  return p;
}

DatasetOptions read_dataset(const Config& root, const std::string& name_in) {
  Config d = root.child("dataset");
  DatasetOptions o;
  o.name = d.get<std::string>("name", name_in.empty() ? "dataset" : name_in);
  if (o.name.empty() || o.name.find('/') != std::string::npos)
    d.fail("name", "must be a non-empty name without '/'");
  // One camera path; the splits use consecutive seeds of it (rotations of the pattern), so no
  // test view repeats a training view.
  const CameraPath path = read_path(d.child("cameras"));
  Config splits = d.child("splits");
  const std::vector<std::pair<const char*, int>> defaults = {{"train", 100}, {"val", 10}, {"test", 20}};
  for (size_t k = 0; k < defaults.size(); ++k) {
    DatasetSplit s;
    s.name = defaults[k].first;
    s.count = splits.get<int>(s.name, defaults[k].second);
    if (s.count < 1 || s.count > 100000) splits.fail(s.name, "must be in [1, 100000]");
    s.path = path;
    s.path.seed = path.seed + k;
    o.splits.push_back(s);
  }
  o.fov_x_deg = d.get<float>("fov_x", o.fov_x_deg);
  if (!(o.fov_x_deg > 0 && o.fov_x_deg < 180)) d.fail("fov_x", "must be in (0, 180) degrees");
  o.alpha = d.get<bool>("alpha", o.alpha);
  o.exr = d.get<bool>("exr", o.exr);
  o.aovs = d.has("aovs") ? parse_aovs(d, "aovs") : std::vector<Aov>{Aov::Depth, Aov::Normal};
  o.noise_ceiling = d.get<bool>("noise_ceiling", o.noise_ceiling);
  o.cache = d.has("cache") ? d.require_path("cache") : fs::path(d.get<std::string>("cache", "runs/datasets"));
  o.background = d.get<std::vector<float>>("background", o.background);
  if (o.background.size() != 3) d.fail("background", "must be an RGB colour [r, g, b]");
  return o;
}

/// FNV-1a, 64 bit: the cache key of a dataset.
uint64_t fnv1a(std::string_view s, uint64_t h = 1469598103934665603ull) {
  for (unsigned char c : s) {
    h ^= c;
    h *= 1099511628211ull;
  }
  return h;
}

/// The bytes that decide what the scene is: a built-in scene's text, or every file the loaders
/// read for it (each path with its size and contents), so a changed mesh, texture or parent
/// file gives another key. An inline scene is part of the resolved config.
std::string scene_identity(const Config& cfg, const Scene& scene) {
  Config node = cfg.node("scene");
  if (!node.is_scalar()) return "inline scene";
  const std::string spec = node.as<std::string>();
  if (spec.rfind("builtin:", 0) == 0) return std::string(builtin_scene_source(spec.substr(8)));
  std::string id;
  for (const std::string& file : scene.files) {
    const std::string bytes = read_file(file);
    id += format("{}|{}|{:016x}\n", file, bytes.size(), fnv1a(bytes));
  }
  return id;
}

/// The resolved config without `threads`: the images are the same bits for any thread count
/// (tested), so `nrlab dataset --threads 1` finds what a run with all cores rendered.
std::string config_identity(const Config& cfg) {
  std::shared_ptr<ConfigNode> root = cfg.raw()->clone();
  std::erase_if(root->entries, [](const ConfigNode::Entry& e) { return e.key == "threads"; });
  return Config(root, "", cfg.schema()).to_yaml();
}


}  // namespace

DatasetJob read_dataset_job(const Config& cfg, const fs::path& out, const std::string& name_in) {
  DatasetJob job;
  job.setup = read_render_setup(cfg, name_in, [&] { job.options = read_dataset(cfg, name_in); });
  // The cache key: the resolved config (defaults included), the scene's files, nrlab's version
  // and the revision of the samplers' sequences (a dataset rendered with other random numbers
  // is not the one this build would render).
  const std::string identity = config_identity(cfg) + "\n--\n" +
                               scene_identity(cfg, job.setup.scene) + "\n--\n" +
                               build_info().version +
                               format(" samplers r{}", kSamplerSequenceRevision);
  job.hash = format("{:016x}", fnv1a(identity));
  const fs::path cached = job.options.cache / (job.options.name + "-" + job.hash.substr(0, 12));
  job.dir = fs::absolute(out.empty() ? cached : out).lexically_normal();
  return job;
}

void check_dataset_config(const Config& cfg) {
  read_dataset_job(cfg, {}, "check");
}

std::optional<Json> DatasetJob::cached(bool explicit_out) const {
  if (!fs::exists(dir / "dataset.json")) return std::nullopt;
  Json info = Json::parse_file((dir / "dataset.json").string());
  if (const Json* h = info.find("hash"); h && h->is_string() && h->as_string() == hash) return info;
  if (explicit_out)
    throw InputError(dir.string(), "holds another dataset (a different config); choose another --out");
  return std::nullopt;
}

std::optional<fs::path> find_cached_dataset(const Config& cfg, const std::string& name) {
  const DatasetJob job = read_dataset_job(cfg, {}, name);
  if (job.cached(false)) return job.dir;
  return std::nullopt;
}

DatasetJobResult run_dataset_job(const Config& cfg, const fs::path& out, const std::string& name_in) {
  Stopwatch wall;
  DatasetJob job = read_dataset_job(cfg, out, name_in);
  RenderSetup& setup = job.setup;
  const DatasetOptions& o = job.options;
  const std::string& hash = job.hash;
  const fs::path& dir = job.dir;
  const Vec2i res = setup.resolution;
  if (std::optional<Json> info = job.cached(!out.empty())) {
    log_info("dataset {} is cached in {}", o.name, dir.string());
    return {dir, true, *info};
  }
  set_num_threads(setup.threads);

  // Rendering: this job's timers and counters start here (a cached dataset, found by a training
  // run, leaves the caller's alone).
  reset_stats();
  // Assemble under a temporary name; rename when complete.
  const fs::path tmp = dir.parent_path() / format(".{}.tmp-{}", dir.filename().string(), getpid());
  std::error_code ec;
  fs::remove_all(tmp, ec);
  fs::create_directories(tmp);
  EmbreeScene accel(setup.scene, setup.accel);
  LightSet lights(setup.scene);
  RenderOptions ro = setup.options;
  ro.aovs = o.aovs;
  ro.progress = false;
  CameraDesc desc = setup.camera.value_or(CameraDesc{});
  desc.projection = CameraDesc::Projection::Perspective;
  desc.aspect = 0;
  const double fov_x = o.fov_x_deg * kPi / 180.0;
  const double aspect = static_cast<double>(res.x) / res.y;
  desc.fov_y_deg = static_cast<float>(2 * std::atan(std::tan(fov_x / 2) / aspect) * 180.0 / kPi);
  const double focal = 0.5 * res.x / std::tan(fov_x / 2);  // pixels

  int total = 0;
  for (const DatasetSplit& s : o.splits) total += s.count;
  ProgressBar bar("dataset", total, "views");
  log_info("dataset {}: {} views at {}x{}, {} spp, {}, {} threads", o.name, total, res.x, res.y,
           setup.sampler->samples_per_pixel(), setup.integrator->to_string(), num_threads());
  double render_seconds = 0;
  int64_t dropped = 0;
  auto render_view = [&](const Transform& pose, const Sampler& sampler) {
    desc.world_from_camera = pose;
    Camera camera(desc, res);
    RenderContext ctx{setup.scene, accel, camera, &lights};
    RenderResult r = render(ctx, *setup.integrator, sampler, setup.filter, ro);
    render_seconds += r.seconds;
    dropped += r.film.stats().dropped_nan + r.film.stats().dropped_inf + r.film.stats().dropped_negative;
    return r;
  };
  Json info = Json::object();
  try {
    for (const DatasetSplit& split : o.splits) {
      const std::vector<Transform> poses = split.path.poses(split.count);
      Json frames = Json::array();
      for (int i = 0; i < split.count; ++i) {
        RenderResult r = render_view(poses[static_cast<size_t>(i)], *setup.sampler);
        const std::string stem = format("{}/r_{:03}", split.name, i);
        Image mean = r.film.mean();
        if (o.exr) write_image(tmp / (stem + ".exr"), mean);
        Image display = setup.integrator->to_display(mean, setup.tone_map).with_channels(o.alpha ? 4 : 3);
        if (o.alpha)
          for (int y = 0; y < res.y; ++y)
            for (int x = 0; x < res.x; ++x) display.at(x, y, 3) = mean.at(x, y, 3);
        WriteOptions raw;
        raw.ldr_encoding = LdrEncoding::Raw;  // to_display() encoded the values already
        write_image(tmp / (stem + ".png"), display, raw);
        for (Aov aov : o.aovs)
          write_image(tmp / format("{}_{}.exr", stem, to_string(aov)), r.aovs->image(aov));
        Json frame = Json::object();
        frame.set("file_path", "./" + stem);
        frame.set("transform_matrix", transform_matrix_json(poses[static_cast<size_t>(i)]));
        frames.push_back(frame);
        if (split.name == "test" && i == 0 && o.noise_ceiling) {
          // The noise ceiling: the same view again with an independent sampler.
          Config seed_cfg = Config::parse(cfg.child("sampler").to_yaml(), "<noise ceiling>", "");
          seed_cfg.apply_override(format("seed={}", 0x5eed0000ull + 1000003ull));
          auto other_sampler = create_sampler(seed_cfg);
          RenderResult again = render_view(poses[0], *other_sampler);
          const Image a = mean.with_channels(3), b = again.film.mean().with_channels(3);
          Json nc = Json::object();
          nc.set("view", "test/r_000");
          // Two identical renders (a noiseless scene) have an infinite PSNR, which JSON writes
          // as null: `identical` says so, and readers take null as no ceiling.
          const double ceiling = psnr_srgb(b, a);
          nc.set("psnr_srgb", ceiling);
          nc.set("identical", std::isinf(ceiling));
          nc.set("rmse", std::sqrt(mse(b, a)));
          nc.set("note", "PSNR between two independent renders of one test view: metrics "
                         "against this ground truth are meaningful only well below it");
          info.set("noise_ceiling", nc);
        }
        bar.update(1);
      }
      Json t = Json::object();
      t.set("camera_angle_x", fov_x);
      t.set("fl_x", focal);
      t.set("fl_y", focal);
      t.set("cx", 0.5 * res.x);
      t.set("cy", 0.5 * res.y);
      t.set("w", res.x);
      t.set("h", res.y);
      t.set("frames", frames);
      write_file_atomic(tmp / format("transforms_{}.json", split.name), t.dump(2) + "\n");
    }
    bar.done();
    info.set("name", o.name);
    info.set("hash", hash);
    info.set("resolution", Json(Json::Array{res.x, res.y}));
    info.set("spp", setup.sampler->samples_per_pixel());
    info.set("integrator", setup.integrator->to_string());
    Json counts = Json::object();
    for (const DatasetSplit& s : o.splits) counts.set(s.name, s.count);
    info.set("views", counts);
    info.set("alpha", o.alpha);
    Json bg = Json::array();
    for (float v : o.background) bg.push_back(v);
    info.set("background", bg);
    Json aovs = Json::array();
    for (Aov a : o.aovs) aovs.push_back(to_string(a));
    info.set("aovs", aovs);
    info.set("render_seconds", render_seconds);
    info.set("wall_seconds", wall.seconds());
    info.set("dropped_samples", dropped);
    info.set("scene", setup.scene.name);
    info.set("provenance", provenance());
    write_file_atomic(tmp / "config.yaml", cfg.to_yaml());
    write_file_atomic(tmp / "dataset.json", info.dump(2) + "\n");
    // summary.json, as every run folder has one (what sweeps and reports read): the render
    // time, and the noise ceiling as the dataset's metrics. The folder appears complete or not
    // at all (the rename below), so it is written last inside it.
    Json summary = make_summary("dataset", "ok", wall.seconds());
    Json d = Json::object();
    d.set("name", o.name);
    d.set("hash", hash);
    d.set("views", total);
    d.set("spp", setup.sampler->samples_per_pixel());
    d.set("integrator", setup.integrator->to_string());
    d.set("sampler", setup.sampler->to_string());
    d.set("render_seconds", render_seconds);
    summary.set("dataset", d);
    if (const Json* nc = info.find("noise_ceiling")) {
      Json metrics = Json::object();
      const double ceiling = nc->at("psnr_srgb").as_number();
      if (std::isfinite(ceiling)) metrics.set("noise_ceiling_psnr_srgb", ceiling);
      metrics.set("noise_ceiling_rmse", nc->at("rmse"));
      summary.set("metrics", metrics);
    }
    write_file_atomic(tmp / "summary.json", summary.dump(2) + "\n");
  } catch (...) {
    fs::remove_all(tmp, ec);
    throw;
  }
  fs::remove_all(dir, ec);
  fs::create_directories(dir.parent_path());
  fs::rename(tmp, dir);
  return {dir, false, info};
}

void register_dataset_job_kind(JobKindRegistry& registry) {
  registry.add("dataset", "render a multi-view dataset (nrlab dataset)", [] {
    JobKind k;
    k.name = "dataset";
    k.schema = "render";  // a dataset config is a render config with a `dataset:` section
    k.time_key = "dataset.render_seconds";
    k.time_label = "render time";
    k.metric = "noise_ceiling_psnr_srgb";
    k.higher_is_better = true;
    k.seed_key = "sampler.seed";
    k.summary_fields = {{"spp", "dataset.spp"}, {"views", "dataset.views"}};
    k.run_facts = {"dataset.integrator", "dataset.sampler"};
    k.check = check_dataset_config;
    return k;
  });
}

}  // namespace nrlab::datasets
