// nrlab dataset: a tiny dataset of the benchmark object in the Blender / instant-ngp format:
// every file is there, the transforms hold each camera's pose (looking at the target, OpenGL
// convention) and intrinsics, PNGs carry coverage as alpha, the noise ceiling is measured, the
// same config is found in the cache, a changed one is not, bad input fails before rendering,
// every key read is documented, and summary.json holds what a sweep of datasets reads.
// nrlab-test-labels: integration
#include "core/base/error.h"
#include "core/base/json.h"
#include "core/base/format.h"
#include "core/base/log.h"
#include "core/image/image_io.h"
#include "datasets/generate/dataset_job.h"
#include "tests/testing/config_docs.h"
#include "tests/testing/testing.h"

namespace nrlab::datasets {
namespace {

namespace fs = std::filesystem;

Config tiny_config(const std::vector<std::string>& overrides = {}) {
  Config cfg = Config::load(testing::source_dir() / "configs/datasets/benchmark_object.yaml", "render");
  cfg.apply_overrides({"film.resolution=[24,16]", "sampler.spp=4", "integrator.max_depth=3",
                       "dataset.splits.train=3", "dataset.splits.val=1", "dataset.splits.test=2",
                       "threads=2"});
  cfg.apply_overrides(overrides);
  return cfg;
}

TEST(DatasetJob, WritesTheBlenderFormatAndCaches) {
  testing::ScratchDir dir;
  set_log_level(LogLevel::Warn);
  DatasetJobResult r = run_dataset_job(tiny_config({"dataset.cache=" + (dir / "cache").string()}), {}, "");
  EXPECT_FALSE(r.cached);
  EXPECT_EQ(r.dir.parent_path(), dir / "cache");
  EXPECT_EQ(r.dir.filename().string().rfind("benchmark_object-", 0), 0u) << r.dir;
  for (const char* f : {"transforms_train.json", "transforms_val.json", "transforms_test.json",
                        "dataset.json", "config.yaml", "train/r_002.png", "train/r_002.exr",
                        "train/r_002_depth.exr", "train/r_002_normal.exr", "val/r_000.png",
                        "test/r_001.png"})
    EXPECT_TRUE(fs::exists(r.dir / f)) << f;
  EXPECT_FALSE(fs::exists(r.dir / "train/r_003.png"));

  const Json t = Json::parse_file((r.dir / "transforms_test.json").string());
  EXPECT_NEAR(t.at("camera_angle_x").as_number(), 40 * kPi / 180, 1e-6);
  EXPECT_EQ(t.at("w").as_number(), 24);
  EXPECT_EQ(t.at("h").as_number(), 16);
  EXPECT_NEAR(t.at("fl_x").as_number(), 12 / std::tan(20 * kPi / 180), 1e-6);
  ASSERT_EQ(t.at("frames").as_array().size(), 2u);
  for (const Json& f : t.at("frames").as_array()) {
    const Json& m = f.at("transform_matrix");
    ASSERT_EQ(m.as_array().size(), 4u);
    // OpenGL camera-to-world: the camera looks down its -z axis, at the target (the origin),
    // from the configured radius.
    Vec3f eye(m.at(0).at(3).as_number(), m.at(1).at(3).as_number(), m.at(2).at(3).as_number());
    Vec3f back(m.at(0).at(2).as_number(), m.at(1).at(2).as_number(), m.at(2).at(2).as_number());
    EXPECT_NEAR(length(eye), 4.f, 1e-4f);
    EXPECT_NEAR(dot(normalize(eye), back), 1.f, 1e-4f);
    EXPECT_GT(eye.y, 0.f) << "on the upper hemisphere";
    EXPECT_EQ(m.at(3).at(3).as_number(), 1);
  }
  // Different splits see the object from different places.
  const Json train = Json::parse_file((r.dir / "transforms_train.json").string());
  EXPECT_NE(train.at("frames").at(0).at("transform_matrix").dump(),
            t.at("frames").at(0).at("transform_matrix").dump());

  // RGBA PNGs: the object covers some pixels, the empty background none.
  Image png = read_image(r.dir / "test/r_000.png");
  ASSERT_EQ(png.channels(), 4);
  float min_a = 1, max_a = 0;
  for (int y = 0; y < png.height(); ++y)
    for (int x = 0; x < png.width(); ++x) {
      min_a = std::min(min_a, png.at(x, y, 3));
      max_a = std::max(max_a, png.at(x, y, 3));
    }
  EXPECT_EQ(min_a, 0.f);
  EXPECT_EQ(max_a, 1.f);
  const Json nc = r.info.at("noise_ceiling");
  EXPECT_GT(nc.at("psnr_srgb").as_number(), 10);
  EXPECT_LT(nc.at("psnr_srgb").as_number(), 80) << "two independent renders differ";
  // summary.json, as every run folder has (what a sweep of datasets reads): the render time,
  // spp and views, and the noise ceiling as the metric.
  const Json summary = Json::parse_file((r.dir / "summary.json").string());
  EXPECT_EQ(summary.at("command").as_string(), "dataset");
  EXPECT_EQ(summary.at("status").as_string(), "ok");
  EXPECT_EQ(summary.at("dataset").at("render_seconds").as_number(),
            r.info.at("render_seconds").as_number());
  EXPECT_EQ(summary.at("dataset").at("spp").as_number(), 4);
  EXPECT_EQ(summary.at("dataset").at("views").as_number(), 6);
  EXPECT_EQ(summary.at("metrics").at("noise_ceiling_psnr_srgb").as_number(),
            nc.at("psnr_srgb").as_number());

  // The same config is cached; another one is a new dataset.
  const auto stamp = fs::last_write_time(r.dir / "dataset.json");
  DatasetJobResult again = run_dataset_job(tiny_config({"dataset.cache=" + (dir / "cache").string()}), {}, "");
  EXPECT_TRUE(again.cached);
  EXPECT_EQ(again.dir, r.dir);
  EXPECT_EQ(fs::last_write_time(r.dir / "dataset.json"), stamp);
  DatasetJobResult other = run_dataset_job(
      tiny_config({"dataset.cache=" + (dir / "cache").string(), "sampler.spp=2"}), {}, "");
  EXPECT_FALSE(other.cached);
  EXPECT_NE(other.dir, r.dir);
  // No temporary folder is left behind.
  int entries = 0;
  for (const auto& e : fs::directory_iterator(dir / "cache")) entries += e.path().filename().string()[0] != '.';
  EXPECT_EQ(entries, 2);
  set_log_level(LogLevel::Info);
  EXPECT_EQ(testing::report_undocumented_keys({"render"}), 0);
}

/// A dataset config of a scene file in `dir` that places `mesh.obj` (a triangle under a
/// constant environment), rendered at 12x12 into `dir`/cache.
Config mesh_dataset(const testing::ScratchDir& dir, int spp = 2) {
  dir.write("scene.yaml",
            "materials: [{name: m, type: diffuse, base_color: [0.5, 0.5, 0.5]}]\n"
            "objects: [{type: mesh, file: mesh.obj, material: m}]\n"
            "environment: {type: constant, radiance: [1, 1, 1]}\n");
  Config cfg = Config::parse(
      format("scene: {}\nfilm: {{resolution: [12, 12]}}\nsampler: {{spp: {}}}\n"
             "integrator: {{type: path, max_depth: 1}}\nthreads: 1\n"
             "dataset: {{splits: {{train: 1, val: 1, test: 1}}, cache: {}, aovs: [],\n"
             "          cameras: {{type: hemisphere, radius: 3, min_elevation: 60, max_elevation: 80}}}}\n",
             (dir / "scene.yaml").string(), spp, (dir / "cache").string()),
      (dir / "dataset.yaml").string(), "render");
  return cfg;
}

TEST(DatasetJob, ACachedDatasetFollowsEveryFileItsSceneLoads) {
  // The cache key covers the mesh the scene file references, not only the scene file.
  testing::ScratchDir dir;
  set_log_level(LogLevel::Warn);
  dir.write("mesh.obj", "v -1 0 -1\nv 1 0 -1\nv 0 0 1\nf 1 3 2\n");
  const DatasetJobResult first = run_dataset_job(mesh_dataset(dir), {}, "mesh");
  EXPECT_FALSE(first.cached);
  EXPECT_TRUE(run_dataset_job(mesh_dataset(dir), {}, "mesh").cached) << "unchanged: from the cache";
  // The same mesh file with another triangle: the scene file did not change, the dataset did.
  dir.write("mesh.obj", "v -1 0 -1\nv 1 0 -1\nv 0 0.5 1\nf 1 3 2\n");
  const DatasetJobResult changed = run_dataset_job(mesh_dataset(dir), {}, "mesh");
  EXPECT_FALSE(changed.cached) << "a changed mesh must not reuse " << first.dir;
  EXPECT_NE(changed.dir, first.dir);
  // The key names the files it covers through the scene: the scene file and the mesh.
  const DatasetJob job = read_dataset_job(mesh_dataset(dir), {}, "mesh");
  ASSERT_EQ(job.setup.scene.files.size(), 2u);
  EXPECT_EQ(fs::path(job.setup.scene.files[0]).filename(), "scene.yaml");
  EXPECT_EQ(fs::path(job.setup.scene.files[1]).filename(), "mesh.obj");
  // The thread count is not part of the key (the images are the same bits for any).
  Config other_threads = mesh_dataset(dir);
  other_threads.apply_override("threads=2");
  EXPECT_TRUE(run_dataset_job(other_threads, {}, "mesh").cached);
  set_log_level(LogLevel::Info);
}

TEST(DatasetJob, ANoiselessDatasetWithAnInfiniteNoiseCeilingLoadsAgain) {
  // One diffuse triangle, outside every camera's view, under a constant environment: every
  // sample of every pixel is the environment's radiance, so two independent renders are
  // identical and the ceiling's PSNR is infinite (written as null, with `identical`). The
  // second run must find the dataset in the cache (it failed to read the null back).
  testing::ScratchDir dir;
  set_log_level(LogLevel::Warn);
  dir.write("mesh.obj", "v 500 0 500\nv 501 0 500\nv 500 0 501\nf 1 3 2\n");
  Config cfg = mesh_dataset(dir, 1);
  cfg.apply_override("film.filter=box");
  const DatasetJobResult first = run_dataset_job(cfg, {}, "flat");
  const Json& nc = first.info.at("noise_ceiling");
  ASSERT_TRUE(nc.at("identical").as_bool()) << nc.dump();
  Config again = mesh_dataset(dir, 1);
  again.apply_override("film.filter=box");
  const DatasetJobResult second = run_dataset_job(again, {}, "flat");
  EXPECT_TRUE(second.cached);
  EXPECT_TRUE(second.info.at("noise_ceiling").at("psnr_srgb").is_null());
  set_log_level(LogLevel::Info);
}

TEST(DatasetJob, BadInputFailsBeforeRendering) {
  testing::ScratchDir dir;
  const fs::path out = dir / "ds";
  NR_EXPECT_THROW_MSG(run_dataset_job(tiny_config({"dataset.splits.test=0"}), out, ""), ConfigError,
                      "dataset.splits.test");
  NR_EXPECT_THROW_MSG(run_dataset_job(tiny_config({"dataset.cameras.type=cube"}), out, ""),
                      ConfigError, "cube");
  NR_EXPECT_THROW_MSG(run_dataset_job(tiny_config({"dataset.fov=30"}), out, ""), ConfigError,
                      "dataset.fov");
  NR_EXPECT_THROW_MSG(run_dataset_job(tiny_config({"dataset.cameras.radius=-1"}), out, ""),
                      ConfigError, "radius");
  EXPECT_FALSE(fs::exists(out));
}

}  // namespace
}  // namespace nrlab::datasets
