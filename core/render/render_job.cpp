#include "core/render/render_job.h"

#include <cmath>

#include "core/accel/embree_scene.h"
#include "core/base/format.h"
#include "core/base/fs.h"
#include "core/base/log.h"
#include "core/base/parallel.h"
#include "core/base/stats.h"
#include "core/camera/camera.h"
#include "core/camera/filter.h"
#include "core/image/image_io.h"
#include "core/image/metrics.h"
#include "core/image/tonemap.h"
#include "core/lights/light.h"
#include "core/render/effects.h"
#include "core/render/renderer.h"
#include "core/run/run_dir.h"
#include "core/sampling/sampler.h"
#include "core/scene/load.h"

namespace nrlab {

namespace {

/// The scene named (or inlined) under `scene`.
Scene load_scene_from(const Config& cfg) {
  Config node = cfg.node("scene");
  if (node.is_map()) return load_scene(node.as_root("scene"), cfg.where("scene").file);
  std::string spec = node.as<std::string>();
  // A relative file path is relative to the config file that names it.
  if (spec.rfind("builtin:", 0) != 0) spec = cfg.require_path("scene").string();
  return load_scene(spec);
}

/// Errors when the camera sits inside a closed, outward-facing mesh whose material is
/// single-sided: every ray would start inside a solid object.
void check_camera_outside(const Scene& scene, const EmbreeScene& accel, const Vec3f& eye) {
  for (size_t i = 0; i < scene.instances.size(); ++i) {
    const Mesh& mesh = scene.meshes[static_cast<size_t>(scene.instances[i].mesh)];
    const Material& mat = scene.materials[static_cast<size_t>(mesh.material)];
    if (mat.double_sided) continue;
    double w = accel.winding_number(i, eye);
    // ~1 means enclosed by an outward-oriented closed mesh (a room seen from inside has -1).
    if (w > 0.5)
      throw InputError(
          scene.source,
          format("the camera at {} is inside the closed object '{}' (winding number {:.3f});"
                 " move the camera, flip the object's normals, or give its material"
                 " double_sided: true if it is a room",
                 eye, scene.instances[i].name, w));
  }
}

/// sqrt of the mean per-pixel variance of the mean over pixels and channels: the expected RMSE
/// of the image against the converged one.
double estimated_rmse(const Film& film) {
  Image var = film.variance_of_mean();
  double sum = 0;
  for (float v : var.values()) sum += v;
  return var.values().empty() ? 0.0 : std::sqrt(sum / static_cast<double>(var.values().size()));
}

}  // namespace

RenderSetup read_render_setup(const Config& cfg, const std::string& name_in,
                              const std::function<void()>& read_more) {
  if (!cfg.has("scene"))
    cfg.fail("scene", "a render config needs a scene (builtin:NAME, a file, or a map)");
  RenderSetup s;
  s.threads = cfg.get<int>("threads", 0);
  if (s.threads < 0) cfg.fail("threads", "must be >= 0 (0 = all cores)");

  Config film_cfg = cfg.child("film");
  s.resolution = film_cfg.get<Vec2i>("resolution", {256, 256});
  if (s.resolution.x <= 0 || s.resolution.y <= 0 || s.resolution.x > 16384 ||
      s.resolution.y > 16384)
    film_cfg.fail("resolution", "must be two integers in [1, 16384]");
  s.filter = PixelFilter::from_config(film_cfg);

  s.sampler = create_sampler(cfg.child("sampler"));
  s.integrator = create_integrator(cfg.child("integrator"));
  s.options = RenderOptions::from_config(cfg.child("render"), s.sampler->samples_per_pixel());
  s.accel = AccelOptions::from_config(cfg.child("accel"));

  Config out_cfg = cfg.child("output");
  s.name = name_in.empty() ? out_cfg.get<std::string>("name", "render") : name_in;
  s.write_exr = out_cfg.get<bool>("exr", true);
  s.write_png = out_cfg.get<bool>("png", true);
  s.write_variance = out_cfg.get<bool>("variance", true);
  s.png_alpha = out_cfg.get<bool>("png_alpha", false);
  s.tone_map = ToneMapOptions::from_config(out_cfg);

  // An optional reference image: the run reports its error against it (RMSE, relMSE, PSNR).
  Config metrics_cfg = cfg.child("metrics");
  if (metrics_cfg.has("reference")) s.reference = metrics_cfg.require_path("reference");

  std::optional<CameraDesc> camera_override;
  if (cfg.has("camera")) camera_override = parse_camera(cfg.child("camera"));
  std::string camera_name = cfg.get<std::string>("camera_name", "");

  if (read_more) read_more();
  {
    ScopedTimer t("load_scene");
    s.scene = load_scene_from(cfg);
  }
  cfg.check_unused();

  // The camera: the config's, the scene's camera of that name, or the scene's first.
  if (camera_override) {
    s.camera = *camera_override;
  } else if (!camera_name.empty()) {
    int i = s.scene.find_camera(camera_name);
    if (i < 0) cfg.fail("camera_name", format("the scene has no camera called '{}'", camera_name));
    s.camera = s.scene.cameras[static_cast<size_t>(i)];
  } else if (!s.scene.cameras.empty()) {
    s.camera = s.scene.cameras[0];
  }
  return s;
}

namespace {

RenderJobResult render_job(const Config& cfg, const fs::path& out, const std::string& name_in,
                           bool check_only) {
  Stopwatch wall;
  if (!check_only) reset_stats();

  RenderSetup setup = read_render_setup(cfg, name_in);
  if (!setup.camera)
    cfg.fail("camera", "the scene defines no camera; add a `camera:` section to the render config");
  Scene& scene = setup.scene;
  const Vec2i resolution = setup.resolution;
  const PixelFilter& filter = setup.filter;
  std::unique_ptr<Sampler>& sampler = setup.sampler;
  std::unique_ptr<Integrator>& integrator = setup.integrator;
  RenderOptions& render_options = setup.options;
  const std::string& name = setup.name;
  const bool write_exr = setup.write_exr, write_png = setup.write_png,
             write_variance = setup.write_variance, png_alpha = setup.png_alpha;
  const ToneMapOptions& tone_map = setup.tone_map;
  const fs::path& reference_path = setup.reference;
  const CameraDesc& cam_desc = *setup.camera;
  Camera camera(cam_desc, resolution);
  if (check_only) return {};
  set_num_threads(setup.threads);

  Image reference;
  if (!reference_path.empty()) {
    reference = read_image(reference_path);
    if (reference.width() != resolution.x || reference.height() != resolution.y)
      throw InputError(reference_path.string(),
                       format("the reference image is {}x{} but the film is {}x{} "
                              "(metrics.reference must be a render of the same view and size)",
                              reference.width(), reference.height(), resolution.x, resolution.y));
    if (!reference.all_finite())
      throw InputError(reference_path.string(), "the reference image holds NaN or Inf values");
    reference = reference.with_channels(3);
  }

  // --- Acceleration structure ------------------------------------------------------------------
  std::unique_ptr<EmbreeScene> accel;
  {
    ScopedTimer t("build_bvh");
    accel = std::make_unique<EmbreeScene>(scene, setup.accel);
  }
  check_camera_outside(scene, *accel, camera.position());
  std::unique_ptr<LightSet> lights;
  if (integrator->needs_lights()) {
    ScopedTimer t("build_lights");
    lights = std::make_unique<LightSet>(scene);
  }

  // --- Render ----------------------------------------------------------------------------------
  RunDir run = RunDir::create("render", name, out);
  run.write_config(cfg);
  log_info("rendering {} ({} triangles) at {}x{}, {} spp, {}, {} threads", scene.name,
           scene.stats().triangles, resolution.x, resolution.y, render_options.spp,
           integrator->to_string(), num_threads());
  try {
    RenderContext ctx{scene, *accel, camera, lights.get()};
    // With a reference, every pass logs its error to metrics.jsonl: the run's convergence
    // against render time (what a report plots).
    std::string metrics_lines;
    if (!reference.empty())
      render_options.on_pass = [&](const Film& film, int spp_done, double seconds) {
        ImageMetrics m = compute_metrics(film.mean().with_channels(3), reference);
        Json line = m.to_json();
        line.set("kind", "eval");
        line.set("step", spp_done);
        line.set("spp", spp_done);
        line.set("seconds", seconds);
        metrics_lines += line.dump() + "\n";
        write_file_atomic(run / "metrics.jsonl", metrics_lines);
      };
    Stopwatch render_watch;
    RenderResult result = render(ctx, *integrator, *sampler, filter, render_options);
    if (!metrics_lines.empty()) run.add_output("metrics", "metrics.jsonl");
    timer("render").add_seconds(render_watch.seconds());
    EmbreeScene::flush_thread_counters();

    // --- Outputs ---------------------------------------------------------------------------------
    {
      ScopedTimer t("write_outputs");
      Image mean = result.film.mean();
      if (write_exr) {
        write_image(run / "image.exr", mean);
        run.add_output("image_exr", "image.exr");
      }
      if (write_png) {
        WriteOptions raw;
        raw.ldr_encoding = LdrEncoding::Raw;  // to_display() already encoded the values
        // The PNG is for viewing: opaque unless asked for coverage as alpha (datasets).
        Image display = integrator->to_display(mean, tone_map).with_channels(png_alpha ? 4 : 3);
        if (png_alpha)
          for (int y = 0; y < display.height(); ++y)
            for (int x = 0; x < display.width(); ++x) display.at(x, y, 3) = mean.at(x, y, 3);
        write_image(run / "image.png", display, raw);
        run.add_output("image_png", "image.png");
      }
      if (write_variance) {
        write_image(run / "variance.exr", result.film.variance_of_mean());
        run.add_output("variance_exr", "variance.exr");
      }
      if (result.aovs)
        for (Aov aov : result.aovs->aovs()) {
          std::string file = "aov_" + to_string(aov) + ".exr";
          write_image(run / file, result.aovs->image(aov));
          run.add_output("aov_" + to_string(aov), file);
        }
    }

    Json summary = make_summary("render", "ok", wall.seconds());
    Json r = Json::object();
    r.set("scene", scene.name);
    r.set("scene_source", scene.source);
    r.set("triangles", static_cast<int64_t>(scene.stats().triangles));
    r.set("integrator", integrator->to_string());
    r.set("sampler", sampler->to_string());
    r.set("resolution", Json(Json::Array{resolution.x, resolution.y}));
    r.set("spp_target", render_options.spp);
    r.set("spp", result.spp_done);
    r.set("render_seconds", result.seconds);
    int64_t rays = result.counters.camera_rays + result.counters.secondary_rays;
    r.set("rays", rays);
    r.set("mrays_per_second",
          result.seconds > 0 ? static_cast<double>(rays) / result.seconds * 1e-6 : 0.0);
    Json film = Json::object();
    film.set("samples", result.film.stats().samples);
    film.set("dropped_nan", result.film.stats().dropped_nan);
    film.set("dropped_inf", result.film.stats().dropped_inf);
    film.set("dropped_negative", result.film.stats().dropped_negative);
    r.set("film", film);
    // The error of the mean image and the samples per pixel a target RMSE needs (RMSE falls as
    // 1 / sqrt(spp) for an unbiased estimator).
    double rmse = estimated_rmse(result.film);
    r.set("estimated_rmse", rmse);
    Json needed = Json::object();
    for (double target : {1e-2, 5e-3, 1e-3})
      needed.set(format("{}", target),
                 rmse > 0 ? std::ceil(result.spp_done * (rmse / target) * (rmse / target)) : 0.0);
    r.set("spp_for_rmse", needed);
    if (const Effects* effects = integrator->effects()) r.set("effects", effects->to_json());
    if (!reference.empty()) {
      // The error of this render against the reference (linear radiance; PSNR/SSIM of the
      // clamped sRGB images), under the same "metrics" key as a training run's.
      ImageMetrics m = compute_metrics(result.film.mean().with_channels(3), reference);
      Json metrics = m.to_json();
      metrics.set("reference", fs::absolute(reference_path).lexically_normal().string());
      summary.set("metrics", metrics);
      log_info("against the reference: {}", m.to_string());
    }
    if (lights) r.set("lights", lights->to_string());
    summary.set("render", r);
    write_summary(run, summary);
    log_info("wrote {} ({:.2f} s, {} Mrays/s)", run.path().string(), wall.seconds(),
             format("{:.2f}", r.at("mrays_per_second").as_number()));
    return {run.path(), summary};
  } catch (const std::exception& e) {
    // Leave a record of the failure; the partial outputs were never renamed into place.
    Json failed = make_summary("render", "failed", wall.seconds(), e.what());
    write_summary(run, failed);
    throw;
  }
}

}  // namespace

RenderJobResult run_render_job(const Config& cfg, const fs::path& out, const std::string& name) {
  return render_job(cfg, out, name, false);
}

void check_render_config(const Config& cfg) {
  render_job(cfg, {}, "", true);
}

void register_render_job_kind(JobKindRegistry& registry) {
  registry.add("render", "path-trace an image (nrlab render)", [] {
    JobKind k;
    k.name = "render";
    k.schema = "render";
    k.time_key = "render.render_seconds";
    k.time_label = "render time";
    k.metric = "rmse";
    k.higher_is_better = false;
    k.seed_key = "sampler.seed";
    k.summary_fields = {{"spp", "render.spp"}};
    k.run_facts = {"render.integrator", "render.sampler"};
    k.check = check_render_config;
    return k;
  });
}

}  // namespace nrlab
