#include "scripts/bench/bench_pathtracer.h"

#include <cstdio>
#include <cstdlib>
#include <functional>

#include <sys/wait.h>
#include <unistd.h>

#include "core/accel/embree_scene.h"
#include "core/base/format.h"
#include "core/base/fs.h"
#include "core/base/log.h"
#include "core/base/parallel.h"
#include "core/camera/camera.h"
#include "core/config/config.h"
#include "core/lights/light.h"
#include "core/render/effects.h"
#include "core/render/renderer.h"
#include "core/sampling/sampler.h"
#include "core/scene/load.h"
#include "core/scene/obj_writer.h"
#include "scripts/bench/bench_util.h"

namespace nrlab {

namespace {

struct RenderTiming {
  double seconds = 0;      ///< best wall time of the render loop
  double cpu_seconds = 0;  ///< best process CPU time of the render loop (all threads)
  int64_t paths = 0, rays = 0;
  std::string effects;
};

Config yaml(const std::string& text) {
  return Config::parse(text, "<bench>", "");
}

/// One timed render of the path tracer configured by `integrator_yaml`.
RenderTiming time_render(const Scene& scene, const EmbreeScene& accel, const LightSet& lights,
                         const Camera& camera, const std::string& integrator_yaml,
                         const PathTracerBenchOptions& o, int batch) {
  auto integrator = create_integrator(yaml(integrator_yaml));
  auto sampler = create_sampler(yaml(format("type: sobol\nspp: {}\n", o.spp)));
  RenderOptions ro;
  ro.spp = o.spp;
  ro.progress = false;
  ro.batch = batch;
  RenderContext ctx{scene, accel, camera, &lights};
  const double cpu0 = process_cpu_seconds();
  RenderResult r = render(ctx, *integrator, *sampler, PixelFilter{}, ro);
  RenderTiming t;
  // Includes prepare() and the tile loop's set-up, which are negligible next to the render.
  t.cpu_seconds = process_cpu_seconds() - cpu0;
  t.seconds = r.seconds;
  t.paths = r.counters.camera_rays;
  t.rays = r.counters.camera_rays + r.counters.secondary_rays;
  t.effects = integrator->effects() ? integrator->effects()->to_string() : "";
  return t;
}

/// The best of `repetitions` renders of each configuration, taken in turns (A B C A B C ...)
/// so that a change in the machine's load hits every configuration alike; `each_turn` runs
/// after every turn's renders, with the best timings so far (the raw Embree passes).
std::vector<RenderTiming> time_renders(
    const Scene& scene, const EmbreeScene& accel, const LightSet& lights, const Camera& camera,
    const std::vector<std::pair<std::string, int>>& configs, const PathTracerBenchOptions& o,
    const std::function<void(const std::vector<RenderTiming>&)>& each_turn = {}) {
  std::vector<RenderTiming> best(configs.size());
  for (RenderTiming& b : best) b.seconds = b.cpu_seconds = 1e30;
  for (int rep = 0; rep < std::max(1, o.repetitions); ++rep) {
    for (size_t c = 0; c < configs.size(); ++c) {
      RenderTiming t = time_render(scene, accel, lights, camera, configs[c].first, o, configs[c].second);
      best[c].cpu_seconds = std::min(best[c].cpu_seconds, t.cpu_seconds);
      if (t.seconds < best[c].seconds) {
        const double cpu = best[c].cpu_seconds;
        best[c] = t;
        best[c].cpu_seconds = cpu;
      }
    }
    if (each_turn) each_turn(best);
  }
  return best;
}

/// The best (wall and CPU seconds) of several timings of one pass.
struct BestPass {
  double seconds = 1e30, cpu_seconds = 1e30;
  template <class F>
  void time(const F& pass) {
    const double cpu0 = process_cpu_seconds();
    Stopwatch w;
    pass();
    seconds = std::min(seconds, w.seconds());
    cpu_seconds = std::min(cpu_seconds, process_cpu_seconds() - cpu0);
  }
};

/// Runs a command, returns its wall time in seconds (or a negative value when it failed).
double time_command(const std::string& command) {
  Stopwatch w;
  int rc = std::system((command + " > /dev/null 2>&1").c_str());
  return rc == 0 ? w.seconds() : -1.0;
}

}  // namespace

int run_pathtracer_bench(const PathTracerBenchOptions& o) {
  set_log_level(LogLevel::Warn);
  const int saved_threads = num_threads();
  set_num_threads(o.threads);
  Scene scene = load_scene(o.scene);
  EmbreeScene accel(scene);
  LightSet lights(scene);
  Camera camera(scene.cameras.at(0), {o.width, o.height});
  const std::string pt = format("type: path\nmax_depth: {}\n", o.max_depth);

  std::printf("path tracer benchmark: %s, %dx%d, %d spp, max_depth %d, %d threads (best of %d,"
              " configurations in turns)\n",
              o.scene.c_str(), o.width, o.height, o.spp, o.max_depth, num_threads(), o.repetitions);
  std::printf("(wall-clock figures depend on the machine's load)\n\n");

  // 1. The path tracer with the effect analysis, with every effect forced on, and one path at a
  //    time instead of the wavefront.
  std::string all_on = pt + "effects: {";
  for (size_t i = 0; i < effect_names().size(); ++i)
    all_on += (i ? ", " : "") + effect_names()[i] + ": true";
  all_on += "}\n";
  // 2. Raw Embree on the path tracer's ray distribution: the rays of one spp, recorded on one
  //    thread, traced after every turn of the renders through the single-ray and the batched
  //    API, each as many times over as add up to the rays of one render (so both sides of the
  //    ratio are best-of timings of runs of about the same length, under the same load).
  RayLog log;
  {
    set_num_threads(1);
    auto integrator = create_integrator(yaml(pt));
    auto sampler = create_sampler(yaml("type: sobol\nspp: 1\n"));
    RenderOptions ro;
    ro.spp = 1;
    ro.progress = false;
    RenderContext ctx{scene, accel, camera, &lights, &log};
    render(ctx, *integrator, *sampler, PixelFilter{}, ro);
    set_num_threads(o.threads);
  }
  const size_t n_rays = log.intersect.size() + log.occluded.size();
  std::vector<std::optional<Hit>> hits(log.intersect.size());
  std::vector<uint8_t> occluded(log.occluded.size());
  auto single_pass = [&] {
    parallel_for(static_cast<int64_t>(log.intersect.size()), 1024, [&](int64_t b, int64_t e, int) {
      for (int64_t i = b; i < e; ++i)
        hits[static_cast<size_t>(i)] = accel.intersect(log.intersect[static_cast<size_t>(i)]);
    });
    parallel_for(static_cast<int64_t>(log.occluded.size()), 1024, [&](int64_t b, int64_t e, int) {
      for (int64_t i = b; i < e; ++i)
        occluded[static_cast<size_t>(i)] =
            accel.occluded(log.occluded[static_cast<size_t>(i)]) ? 1 : 0;
    });
  };
  auto batched_pass = [&] {
    accel.intersect(log.intersect, hits, false);
    accel.occluded(log.occluded, occluded, false);
  };
  single_pass();  // warm
  BestPass single, batched;
  int64_t passes = 0;  // set in the first turn from the render's ray count (the same each turn)
  auto raw_embree_turn = [&](const std::vector<RenderTiming>& best) {
    if (passes == 0)
      passes = std::max<int64_t>(1, best[0].rays / static_cast<int64_t>(std::max<size_t>(1, n_rays)));
    single.time([&] {
      for (int64_t k = 0; k < passes; ++k) single_pass();
    });
    batched.time([&] {
      for (int64_t k = 0; k < passes; ++k) batched_pass();
    });
  };

  const int wavefront = RenderOptions{}.batch;
  const std::vector<RenderTiming> timings =
      time_renders(scene, accel, lights, camera, {{pt, wavefront}, {all_on, wavefront}, {pt, 1}},
                   o, raw_embree_turn);
  const RenderTiming &analyzed = timings[0], &forced = timings[1], &one_path = timings[2];
  const double raw_rays = static_cast<double>(n_rays) * static_cast<double>(passes) * 1e-6;
  const double single_best = raw_rays / single.seconds, batched_best = raw_rays / batched.seconds;
  auto line = [&](const char* what, const RenderTiming& t) {
    std::printf("  %-24s %7.3f s  %7.3f Mpaths/s  %7.2f Mrays/s   effects: %s\n", what, t.seconds,
                static_cast<double>(t.paths) / t.seconds * 1e-6,
                static_cast<double>(t.rays) / t.seconds * 1e-6, t.effects.c_str());
  };
  std::printf("path tracer:\n");
  line("effects from analysis", analyzed);
  line("every effect forced on", forced);
  line("one path at a time", one_path);
  std::printf("  time saved by simulating only the needed effects: %.1f%%\n",
              100.0 * (forced.seconds - analyzed.seconds) / forced.seconds);
  std::printf("  rays/s of the wavefront (batches of %d paths) over one path at a time: %.2fx\n\n",
              RenderOptions{}.batch, one_path.seconds / analyzed.seconds);

  const double pt_rays = static_cast<double>(analyzed.rays) / analyzed.seconds * 1e-6;
  std::printf(
      "raw Embree on the path tracer's rays (%zu closest-hit + %zu shadow rays from 1 spp, traced\n"
      "%lld times per turn):\n",
      log.intersect.size(), log.occluded.size(), static_cast<long long>(passes));
  std::printf("  single-ray API %7.2f Mrays/s, batched API %7.2f Mrays/s (best)\n", single_best,
              batched_best);
  std::printf(
      "  path tracer rays/s / raw Embree rays/s = %.2f (single-ray), %.2f (batched); goal >= "
      "0.6\n",
      pt_rays / single_best, pt_rays / batched_best);
  // The same ratio per CPU second: wall-clock figures taken minutes apart on a loaded machine
  // can disagree by a factor of two, CPU time is disturbed far less.
  const double pt_rays_cpu = static_cast<double>(analyzed.rays) / analyzed.cpu_seconds * 1e-6;
  std::printf(
      "  per CPU second: path tracer %.2f Mrays/s, raw Embree %.2f (single-ray), %.2f (batched); "
      "ratio %.2f (single-ray), %.2f (batched)\n\n",
      pt_rays_cpu, raw_rays / single.cpu_seconds, raw_rays / batched.cpu_seconds,
      pt_rays_cpu * single.cpu_seconds / raw_rays, pt_rays_cpu * batched.cpu_seconds / raw_rays);

  // 3. Embree's tutorial path tracer on the scene exported as OBJ.
  if (!o.embree_pathtracer.empty()) {
    fs::path dir = fs::temp_directory_path() / format("nrlab-bench-{}", static_cast<int>(getpid()));
    fs::create_directories(dir);
    write_obj(scene, dir / "scene.obj");
    // Embree's OBJ loader ignores emission (Ke): give it a point light at the centre of the
    // scene's emitters (or above the scene) and render ours with the same point light too.
    Vec3f light_pos = scene.bounds().center();
    Rgb light_rgb(0.f);
    Scene point_scene = scene;
    {
      Bounds3f emit;
      double power = 0;
      for (const auto& inst : scene.instances) {
        const Mesh& m = scene.meshes[static_cast<size_t>(inst.mesh)];
        const Material& mat = scene.materials[static_cast<size_t>(m.material)];
        if (!mat.is_emissive()) continue;
        for (size_t t = 0; t < m.triangles.size(); ++t) {
          for (uint32_t v : {m.triangles[t].x, m.triangles[t].y, m.triangles[t].z})
            emit.expand(inst.world_from_object.point(m.positions[v]));
          power += 0.5 * m.triangle_area(t) * kPi * luminance(mat.emitted_radiance());
        }
      }
      if (!emit.empty())
        light_pos = emit.center() - Vec3f(0, 0.01f * scene.bounds().diagonal().y, 0);
      light_rgb = Rgb(static_cast<float>(std::max(1.0, power) / (4 * kPi)));
      for (auto& mat : point_scene.materials) mat.emission = Rgb(0.f);
      Light l;
      l.type = Light::Type::Point;
      l.position = light_pos;
      l.intensity = light_rgb;
      point_scene.lights.push_back(l);
    }
    const CameraDesc& cd = scene.cameras.at(0);
    Vec3f eye = cd.world_from_camera.point(Vec3f(0.f));
    Vec3f at = eye + cd.world_from_camera.vector({0, 0, -1});
    Vec3f up = cd.world_from_camera.vector({0, 1, 0});
    std::string base = format(
        "{} -i {} --vp {} {} {} --vi {} {} {} --vu {} {} {} --fov {} --size {} {} "
        "--max-path-length {} --threads {} "
        "--pointlight {} {} {} {} {} {}",
        o.embree_pathtracer, (dir / "scene.obj").string(), eye.x, eye.y, eye.z, at.x, at.y, at.z,
        up.x, up.y, up.z, cd.fov_y_deg, o.width, o.height, o.max_depth, o.threads, light_pos.x,
        light_pos.y, light_pos.z, light_rgb.x, light_rgb.y, light_rgb.z);
    // Start-up (scene load, BVH) is measured with 1 spp and subtracted.
    double t1 = time_command(base + " --spp 1 -o " + (dir / "one.ppm").string());
    double tn = time_command(base + format(" --spp {} -o ", o.spp) + (dir / "many.ppm").string());
    EmbreeScene point_accel(point_scene);
    LightSet point_lights(point_scene);
    RenderTiming ours_point =
        time_renders(point_scene, point_accel, point_lights, camera, {{pt, RenderOptions{}.batch}}, o)[0];
    const double pixels_spp = static_cast<double>(o.width) * o.height * o.spp;
    std::printf(
        "Embree's tutorial path tracer (%s, OBJ export, point light, max path length %d):\n",
        o.embree_pathtracer.c_str(), o.max_depth);
    if (t1 < 0 || tn < 0) {
      std::printf("  could not run '%s' (install embree-tools)\n", o.embree_pathtracer.c_str());
    } else {
      double per = std::max(1e-9, tn - t1) / (pixels_spp - static_cast<double>(o.width) * o.height);
      std::printf(
          "  embree pathtracer: %.3f s for %d spp (%.3f s start-up and 1 spp); %.1f ns per sample "
          "per pixel\n",
          tn, o.spp, t1, per * 1e9);
      std::printf(
          "  nrlab path tracer: %.3f s for %d spp (same point light);        %.1f ns per sample "
          "per pixel\n",
          ours_point.seconds, o.spp, ours_point.seconds / pixels_spp * 1e9);
      std::printf(
          "  nrlab path tracer: %.3f s for %d spp (the scene's area light);  %.1f ns per sample "
          "per pixel\n",
          analyzed.seconds, o.spp, analyzed.seconds / pixels_spp * 1e9);
      std::printf("  ratio of time per sample per pixel, nrlab / embree (point light): %.2f\n",
                  ours_point.seconds / pixels_spp / per);
    }
    std::error_code ec;
    fs::remove_all(dir, ec);
  }
  set_num_threads(saved_threads);
  set_log_level(LogLevel::Info);
  return 0;
}

}  // namespace nrlab
