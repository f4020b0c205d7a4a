#include "scripts/bench/bench_embree.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <optional>

#include "core/accel/embree_device.h"
#include "core/accel/embree_scene.h"
#include "core/accel/interaction.h"
#include "core/base/format.h"
#include "core/base/parallel.h"
#include "core/base/stats.h"
#include "core/camera/camera.h"
#include "core/math/frame.h"
#include "scripts/bench/bench_util.h"

namespace nrlab {

namespace {

// --- Procedural geometry
// --------------------------------------------------------------------------

/// Terrain height: broad hills plus fine ripples, so the fine tessellation matters.
float terrain_height(float x, float z) {
  return 1.2f * std::sin(0.35f * x) * std::cos(0.25f * z) + 0.4f * std::sin(1.1f * x + 0.7f * z) +
         0.05f * std::sin(7.f * x) * std::sin(5.f * z);
}

/// An n x n quad grid over [-half, half]^2 in the xz-plane, displaced along y.
Mesh make_terrain(int n, float half) {
  Mesh m;
  m.name = "terrain";
  m.material = 0;
  const size_t nv = static_cast<size_t>(n + 1);
  m.positions.reserve(nv * nv);
  m.normals.reserve(nv * nv);
  m.uvs.reserve(nv * nv);
  const float h = 1e-3f;  // central-difference step for the normals
  for (int j = 0; j <= n; ++j) {
    for (int i = 0; i <= n; ++i) {
      const float u = static_cast<float>(i) / n, v = static_cast<float>(j) / n;
      const float x = -half + 2 * half * u, z = -half + 2 * half * v;
      m.positions.emplace_back(x, terrain_height(x, z), z);
      const float dx = (terrain_height(x + h, z) - terrain_height(x - h, z)) / (2 * h);
      const float dz = (terrain_height(x, z + h) - terrain_height(x, z - h)) / (2 * h);
      m.normals.push_back(normalize(Vec3f(-dx, 1.f, -dz)));
      m.uvs.emplace_back(u, v);
    }
  }
  m.triangles.reserve(2 * static_cast<size_t>(n) * n);
  for (int j = 0; j < n; ++j) {
    for (int i = 0; i < n; ++i) {
      const auto a = static_cast<uint32_t>(j * (n + 1) + i), b = a + 1,
                 c = a + static_cast<uint32_t>(n + 1), d = c + 1;
      // Counter-clockwise seen from above (+y).
      m.triangles.push_back({a, c, d});
      m.triangles.push_back({a, d, b});
    }
  }
  return m;
}

/// A latitude-longitude sphere with a bumpy radius ("rock"), outward counter-clockwise.
Mesh make_rock(int n_lat, int n_lon, float bumpiness) {
  Mesh m;
  m.name = "rock";
  m.material = 0;
  for (int i = 0; i <= n_lat; ++i) {
    const float theta = kPi * static_cast<float>(i) / n_lat;
    for (int j = 0; j <= n_lon; ++j) {
      const float phi = 2 * kPi * static_cast<float>(j % n_lon) / n_lon;
      const Vec3f d(std::sin(theta) * std::cos(phi), std::cos(theta),
                    std::sin(theta) * std::sin(phi));
      const float r = 1.f + bumpiness * std::sin(5 * theta) * std::cos(3 * phi + 1.f);
      m.positions.push_back(d * r);
      m.normals.push_back(d);
    }
  }
  auto id = [&](int i, int j) { return static_cast<uint32_t>(i * (n_lon + 1) + j); };
  for (int i = 0; i < n_lat; ++i) {
    for (int j = 0; j < n_lon; ++j) {
      // The pole rows give some zero-area triangles: the accelerator skips them.
      m.triangles.push_back({id(i, j), id(i, j + 1), id(i + 1, j + 1)});
      m.triangles.push_back({id(i, j), id(i + 1, j + 1), id(i + 1, j)});
    }
  }
  return m;
}

/// SplitMix64 step: a deterministic stream per ray.
uint64_t mix(uint64_t z) {
  z += 0x9e3779b97f4a7c15ull;
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
  return z ^ (z >> 31);
}
float to_unit(uint64_t bits) {
  return static_cast<float>(bits >> 40) * 0x1p-24f;
}

// --- Measurement
// ----------------------------------------------------------------------------------

/// One row: a ray kind through the three APIs.
struct Row {
  std::string scene, mode, kind;
  int threads = 1;
  size_t n_rays = 0;
  double hit_fraction = 0;
  Throughput single, stream, packet;
};

struct BuildRow {
  std::string scene, mode;
  int threads = 1;
  size_t triangles = 0;
  double best = 0, median = 0;  ///< seconds
};

/// Camera rays for the film, in 8x8 tiles (coherent neighbours in a batch).
std::vector<Ray> camera_rays(const CameraDesc& desc, int width, int height) {
  Camera camera(desc, Vec2i(width, height));
  std::vector<Ray> rays;
  rays.reserve(static_cast<size_t>(width) * height);
  constexpr int kTile = 8;
  for (int ty = 0; ty < height; ty += kTile)
    for (int tx = 0; tx < width; tx += kTile)
      for (int y = ty; y < std::min(height, ty + kTile); ++y)
        for (int x = tx; x < std::min(width, tx + kTile); ++x)
          rays.push_back(camera.generate_ray(
              Vec2f(static_cast<float>(x) + 0.5f, static_cast<float>(y) + 0.5f)));
  return rays;
}

/// Cosine-distributed directions around the normal facing the viewer, one per camera hit.
std::vector<Ray> bounce_rays(const EmbreeScene& accel, const std::vector<Ray>& camera,
                             const std::vector<std::optional<Hit>>& hits, uint64_t seed) {
  std::vector<Ray> rays;
  for (size_t i = 0; i < hits.size(); ++i) {
    if (!hits[i]) continue;
    const SurfaceInteraction si = accel.interaction(camera[i], *hits[i]);
    const Vec3f n = face_forward(si.n, si.wo);
    const uint64_t r = mix(seed ^ mix(i));
    const float u1 = to_unit(r), u2 = to_unit(mix(r));
    const float radius = std::sqrt(u1), phi = 2 * kPi * u2;
    const Vec3f local(radius * std::cos(phi), radius * std::sin(phi),
                      std::sqrt(std::max(0.f, 1 - u1)));
    rays.push_back(spawn_ray(si, Frame::from_z(n).to_world(local)));
  }
  return rays;
}

/// The three APIs on `rays` (intersect or occluded).
Row measure_rays(EmbreeScene& accel, const std::vector<Ray>& rays, bool coherent, bool occlusion,
                 int repetitions) {
  Row row;
  row.n_rays = rays.size();
  std::vector<std::optional<Hit>> hits(rays.size());
  std::vector<uint8_t> occluded(rays.size());
  const auto n = static_cast<int64_t>(rays.size());
  row.single = measure(repetitions, rays.size(), [&] {
    parallel_for(n, 1024, [&](int64_t b, int64_t e, int) {
      for (int64_t i = b; i < e; ++i) {
        const auto k = static_cast<size_t>(i);
        if (occlusion)
          occluded[k] = accel.occluded(rays[k]) ? 1 : 0;
        else
          hits[k] = accel.intersect(rays[k]);
      }
    });
  });
  size_t n_hit = 0;
  for (size_t i = 0; i < rays.size(); ++i) n_hit += occlusion ? occluded[i] : (hits[i] ? 1 : 0);
  row.hit_fraction =
      rays.empty() ? 0 : static_cast<double>(n_hit) / static_cast<double>(rays.size());
  for (BatchApi api : {BatchApi::Stream, BatchApi::Packet}) {
    accel.set_batch_api(api);
    Throughput t = measure(repetitions, rays.size(), [&] {
      if (occlusion)
        accel.occluded(rays, occluded, coherent);
      else
        accel.intersect(rays, hits, coherent);
    });
    (api == BatchApi::Stream ? row.stream : row.packet) = t;
  }
  accel.set_batch_api(BatchApi::Auto);
  return row;
}

std::string cell(const Throughput& t) {
  return format("{:>6.2f} / {:>6.2f} ({:>5.2f})", t.best, t.median, t.per_cpu_second);
}

}  // namespace

Scene make_dense_bench_scene(size_t min_triangles) {
  Scene s;
  s.name = "dense";
  s.source = "procedural:dense_bench";
  Material ground;
  ground.name = "ground";
  s.materials.push_back(ground);
  // Rocks: one mesh instanced many times (Embree instancing), plus two unique objects.
  s.meshes.push_back(make_rock(48, 96, 0.15f));
  const size_t n_rocks = 24;
  for (size_t i = 0; i < n_rocks; ++i) {
    const uint64_t r = mix(1000 + i);
    const float x = -15.f + 30.f * to_unit(r), z = -15.f + 30.f * to_unit(mix(r));
    const float scale = 0.4f + 0.8f * to_unit(mix(mix(r)));
    s.instances.push_back(
        Instance{format("rock{}", i), 0,
                 Transform::translate(Vec3f(x, terrain_height(x, z), z)) *
                     Transform::rotate(360.f * to_unit(mix(r + 7)), Vec3f(0.3f, 1.f, 0.2f)) *
                     Transform::scale(Vec3f(scale, 0.7f * scale, 1.1f * scale))});
  }
  s.meshes.push_back(make_rock(96, 192, 0.05f));
  s.instances.push_back(
      Instance{"boulder", 1, Transform::translate(Vec3f(0.f, 2.f, 0.f)) * Transform::scale(2.5f)});
  size_t object_triangles = n_rocks * s.meshes[0].triangles.size() + s.meshes[1].triangles.size();
  // The terrain takes the rest: 2 n^2 >= remaining triangles.
  const size_t remaining = min_triangles > object_triangles ? min_triangles - object_triangles : 2;
  const int n = static_cast<int>(std::ceil(std::sqrt(static_cast<double>(remaining) / 2.0)));
  s.meshes.push_back(make_terrain(std::max(1, n), 20.f));
  s.instances.push_back(Instance{"terrain", 2, Transform()});
  for (auto& m : s.meshes) m.material = 0;
  CameraDesc cam;
  cam.name = "overview";
  cam.world_from_camera =
      Transform::look_at(Vec3f(0.f, 9.f, 26.f), Vec3f(0.f, 0.f, 0.f), Vec3f(0.f, 1.f, 0.f));
  cam.fov_y_deg = 45.f;
  s.cameras.push_back(cam);
  return s;
}

int run_embree_bench(const EmbreeBenchOptions& options) {
  // The thread count is changed per configuration and restored however the run ends.
  struct RestoreThreads {
    int n = num_threads();
    ~RestoreThreads() { set_num_threads(n); }
  } restore_threads;
  std::vector<Row> rows;
  std::vector<BuildRow> builds;
  std::printf(
      "nrlab bench embree: %dx%d camera rays, best / median of %d passes (Mrays/s); builds best / "
      "median of %d.\n",
      options.width, options.height, options.repetitions, options.build_repetitions);
  std::printf(
      "The machine may be shared and loaded: compare columns measured in the same run only.\n\n");
  for (const BenchScene& bench : options.scenes) {
    const SceneStats stats = bench.scene.stats();
    std::printf("scene '%s': %zu triangles (%zu unique), %zu instances\n", bench.name.c_str(),
                stats.triangles, stats.unique_triangles, stats.instances);
    const std::vector<Ray> primary = camera_rays(bench.camera, options.width, options.height);
    for (bool robust : {false, true}) {
      const std::string mode = robust ? "robust" : "default";
      for (int threads : options.thread_counts) {
        set_num_threads(threads);
        AccelOptions accel_options;
        accel_options.robust = robust;
        // 1. BVH builds (the scene built last is measured below).
        std::vector<double> build_seconds;
        std::optional<EmbreeScene> accel;
        for (int b = 0; b < std::max(1, options.build_repetitions); ++b) {
          accel.reset();
          accel.emplace(bench.scene, accel_options);
          build_seconds.push_back(accel->build_seconds());
        }
        std::sort(build_seconds.begin(), build_seconds.end());
        builds.push_back({bench.name, mode, threads, accel->triangle_count(), build_seconds.front(),
                          build_seconds[build_seconds.size() / 2]});
        // 2. Camera rays (coherent), then bounces and occlusion from their hits (incoherent).
        Row cam = measure_rays(*accel, primary, true, false, options.repetitions);
        cam.kind = "camera";
        std::vector<std::optional<Hit>> hits(primary.size());
        accel->intersect(primary, hits, true);
        const std::vector<Ray> bounces = bounce_rays(*accel, primary, hits, options.seed);
        Row bounce = measure_rays(*accel, bounces, false, false, options.repetitions);
        bounce.kind = "bounce";
        Row ao = measure_rays(*accel, bounces, false, true, options.repetitions);
        ao.kind = "bounce occluded";
        for (Row* r : {&cam, &bounce, &ao}) {
          r->scene = bench.name;
          r->mode = mode;
          r->threads = threads;
          rows.push_back(*r);
        }
      }
    }
  }
  // Tables.
  std::printf("\nBVH build (EmbreeScene construction, medium quality):\n");
  std::printf("%-10s %-8s %7s %10s %18s\n", "scene", "mode", "threads", "triangles",
              "seconds best/med");
  for (const BuildRow& b : builds)
    std::printf("%-10s %-8s %7d %10zu %8.3f / %-8.3f\n", b.scene.c_str(), b.mode.c_str(), b.threads,
                b.triangles, b.best, b.median);
  std::printf(
      "\nRay throughput in Mrays/s: wall-clock best / median (per CPU-second, best); hit = "
      "fraction of rays\n"
      "that hit (or were occluded). single-ray API = rtcIntersect1/rtcOccluded1 per ray in a "
      "parallel loop,\n"
      "stream = rtcIntersect1M/rtcOccluded1M, packet = rtcIntersect16/rtcOccluded16 (batched "
      "API):\n");
  std::printf("%-10s %-8s %7s %-16s %8s %5s  %-23s  %-23s  %-23s\n", "scene", "mode", "threads",
              "rays", "count", "hit", "single-ray API", "stream", "packet 16");
  for (const Row& r : rows)
    std::printf("%-10s %-8s %7d %-16s %8zu %5.2f  %s  %s  %s\n", r.scene.c_str(), r.mode.c_str(),
                r.threads, r.kind.c_str(), r.n_rays, r.hit_fraction, cell(r.single).c_str(),
                cell(r.stream).c_str(), cell(r.packet).c_str());

  // Against Embree's own tutorials (per core, their shading included).
  std::printf(
      "\nCompared with Embree's tutorials on this machine (1M triangles, 512x512; per core %.1f "
      "Mrays/s for\n"
      "shaded camera rays, %.1f for incoherent AO rays; theirs include shading, ours only trace), "
      "per\n"
      "CPU-second, default mode:\n",
      options.reference_camera_mrays, options.reference_incoherent_mrays);
  for (const Row& r : rows) {
    if (r.mode != "default") continue;
    const double reference =
        r.kind == "camera" ? options.reference_camera_mrays : options.reference_incoherent_mrays;
    const bool stream_wins = r.stream.per_cpu_second >= r.packet.per_cpu_second;
    const double batch = std::max(r.stream.per_cpu_second, r.packet.per_cpu_second);
    std::printf(
        "  %-10s %-16s %d thread%s: single-ray %5.2f (%3.0f%% of %.1f), batched %5.2f (%3.0f%%, %s "
        "faster)\n",
        r.scene.c_str(), r.kind.c_str(), r.threads, r.threads > 1 ? "s" : " ",
        r.single.per_cpu_second, 100.0 * r.single.per_cpu_second / reference, reference, batch,
        100.0 * batch / reference, stream_wins ? "stream" : "packet");
  }
  std::printf(
      "BatchApi::Auto (the default) uses packets for incoherent intersect() and the stream API "
      "otherwise.\n");
  return 0;
}

}  // namespace nrlab
