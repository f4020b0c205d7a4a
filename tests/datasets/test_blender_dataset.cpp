// The Blender / instant-ngp loader: it reads back what `nrlab dataset` writes (poses,
// intrinsics, RGBA composited over the background), instant-ngp's transforms.json with fl_x,
// per-frame intrinsics and aabb_scale, and names the file and frame for every kind of bad input.
#include "core/base/error.h"
#include "core/base/json.h"
#include "core/base/log.h"
#include "core/image/color.h"
#include "core/image/image_io.h"
#include "datasets/formats/blender_dataset.h"
#include "datasets/generate/dataset_job.h"
#include "tests/testing/testing.h"

namespace nrlab::datasets {
namespace {

namespace fs = std::filesystem;

TEST(BlenderDataset, ReadsBackWhatTheDatasetJobWrites) {
  testing::ScratchDir dir;
  set_log_level(LogLevel::Warn);
  Config cfg = Config::load(testing::source_dir() / "configs/datasets/benchmark_object.yaml", "render");
  cfg.apply_overrides({"film.resolution=[20,12]", "sampler.spp=2", "integrator.max_depth=2",
                       "dataset.splits.train=3", "dataset.splits.val=1", "dataset.splits.test=1",
                       "dataset.noise_ceiling=false", "threads=2"});
  DatasetJobResult job = run_dataset_job(cfg, dir / "ds", "");
  set_log_level(LogLevel::Info);

  MultiViewSplit train = load_blender_split(job.dir, "train");
  ASSERT_EQ(train.frames.size(), 3u);
  EXPECT_EQ(train.split, "train");
  EXPECT_TRUE(train.has_alpha);
  const Json t = Json::parse_file((job.dir / "transforms_train.json").string());
  for (size_t i = 0; i < 3; ++i) {
    const DatasetFrame& f = train.frames[i];
    EXPECT_EQ(f.image_path.filename(), format("r_{:03}.png", i)) << "the extension is found";
    const Json& m = t.at("frames").at(i).at("transform_matrix");
    for (int r = 0; r < 4; ++r)
      for (int c = 0; c < 4; ++c)
        EXPECT_FLOAT_EQ(f.world_from_camera.matrix().m[r][c], m.at(r).at(c).as_number());
    EXPECT_NEAR(f.intrinsics.fx, 10 / std::tan(20 * kPi / 180), 1e-3);
    EXPECT_DOUBLE_EQ(f.intrinsics.fy, f.intrinsics.fx);
    EXPECT_DOUBLE_EQ(f.intrinsics.cx, 10);
    EXPECT_DOUBLE_EQ(f.intrinsics.cy, 6);
    EXPECT_EQ(f.rgb.width(), 20);
    EXPECT_EQ(f.rgb.channels(), 3);
  }
  // Where nothing covers a pixel, the background shows: white by default, or as asked.
  MultiViewSplit black = load_blender_split(job.dir, "test", LoadOptions{true, Vec3f(0.f)});
  MultiViewSplit white = load_blender_split(job.dir, "test");
  const DatasetFrame &b = black.frames[0], &w = white.frames[0];
  int empty = 0;
  for (int y = 0; y < 12; ++y)
    for (int x = 0; x < 20; ++x)
      if (b.alpha.at(x, y, 0) == 0.f) {
        ++empty;
        EXPECT_EQ(b.rgb.at(x, y, 1), 0.f);
        EXPECT_EQ(w.rgb.at(x, y, 1), 1.f);
      }
  EXPECT_GT(empty, 0);
}

TEST(BlenderDataset, ReadsTheCheckedInFixture) {
  const fs::path root = testing::source_dir() / "datasets/fixtures/tiny_object";
  MultiViewSplit train = load_blender_split(root, "train"), test = load_blender_split(root, "test");
  EXPECT_EQ(train.frames.size(), 16u);
  EXPECT_EQ(test.frames.size(), 4u);
  EXPECT_TRUE(train.has_alpha);
  for (const DatasetFrame& f : train.frames) {
    EXPECT_EQ(f.intrinsics.width, 32);
    EXPECT_NEAR(length(f.world_from_camera.point(Vec3f(0.f))), 4.f, 1e-4f);
  }
}

/// A 4x3 RGB PNG and an instant-ngp style transforms.json around it.
struct NgpFiles {
  testing::ScratchDir dir;
  NgpFiles() { write_image(dir / "images/a.png", Image(4, 3, 3, 0.25f)); }
  fs::path transforms(const std::string& frame_extra, const std::string& top = "\"fl_x\": 5,") {
    return dir.write("transforms.json",
                     "{" + top + " \"aabb_scale\": 4, \"frames\": [{\"file_path\": \"images/a.png\","
                     " \"transform_matrix\": [[1,0,0,0],[0,1,0,0],[0,0,1,2],[0,0,0,1]]" +
                     frame_extra + "}]}");
  }
};

TEST(BlenderDataset, ReadsInstantNgpTransforms) {
  NgpFiles f;
  f.transforms(", \"cx\": 1.5, \"fl_y\": 6");
  MultiViewSplit s = load_blender_split(f.dir.path(), "train");
  EXPECT_EQ(s.split, "all") << "transforms.json holds every frame";
  EXPECT_EQ(s.aabb_scale, 4);
  EXPECT_FALSE(s.has_alpha);
  ASSERT_EQ(s.frames.size(), 1u);
  const Intrinsics& k = s.frames[0].intrinsics;
  EXPECT_EQ(k.fx, 5);
  EXPECT_EQ(k.fy, 6) << "per-frame values win";
  EXPECT_EQ(k.cx, 1.5);
  EXPECT_EQ(k.cy, 1.5) << "the centre by default";
  EXPECT_EQ(k.width, 4);
  // Display values as stored: the file holds linear 0.25 sRGB-encoded.
  EXPECT_NEAR(s.frames[0].rgb.at(0, 0, 0), linear_to_srgb(0.25f), 1.f / 255);
  EXPECT_EQ(s.frames[0].world_from_camera.point(Vec3f(0.f)), Vec3f(0, 0, 2));
}

TEST(BlenderDataset, BadFilesNameTheProblem) {
  NgpFiles f;
  auto fails = [&](const std::string& frame_extra, const std::string& top, const std::string& msg) {
    NR_EXPECT_THROW_MSG(load_blender_split(f.transforms(frame_extra, top), "train"), InputError, msg);
  };
  fails("", "", "no intrinsics");
  fails("", "\"camera_angle_x\": 4,", "camera_angle_x");
  fails(", \"w\": 5", "\"fl_x\": 5,", "is 4x3 but the cameras say 5x");
  NR_EXPECT_THROW_MSG(
      load_blender_split(f.dir.write("transforms.json",
                                     "{\"fl_x\": 5, \"frames\": [{\"file_path\": \"images/b\", "
                                     "\"transform_matrix\": [[1,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,0,1]]}]}"),
                         "train"),
      InputError, "images/b' not found");
  NR_EXPECT_THROW_MSG(
      load_blender_split(f.dir.write("transforms.json",
                                     "{\"fl_x\": 5, \"frames\": [{\"file_path\": \"images/a.png\", "
                                     "\"transform_matrix\": [[1,0,0,0],[0,1,0,0],[0,0,1,0]]}]}"),
                         "train"),
      InputError, "frame 0: 'transform_matrix' must be a 4x4");
  NR_EXPECT_THROW_MSG(
      load_blender_split(f.dir.write("transforms.json",
                                     "{\"fl_x\": 5, \"frames\": [{\"file_path\": \"images/a.png\", "
                                     "\"transform_matrix\": [[1,0,0,0],[0,3,0,0],[0,0,1,0],[0,0,0,1]]}]}"),
                         "train"),
      InputError, "not a rotation");
  NR_EXPECT_THROW_MSG(
      load_blender_split(f.dir.write("transforms.json",
                                     "{\"fl_x\": 5, \"frames\": [{\"file_path\": \"images/a.png\", "
                                     "\"transform_matrix\": [[1,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,0,\"x\"]]}]}"),
                         "train"),
      InputError, "not a finite number");
  NR_EXPECT_THROW_MSG(load_blender_split(f.dir.write("transforms.json", "{\"frames\": []}"), "train"),
                      InputError, "no frames");
  NR_EXPECT_THROW_MSG(load_blender_split(f.dir.write("transforms.json", "{\"frames\": [{}"), "train"),
                      InputError, "transforms.json");
  NR_EXPECT_THROW_MSG(load_blender_split(f.dir / "nothere", "test"), InputError, "no transforms");
  // NaN pixels in an EXR frame.
  Image nan_img(4, 3, 3, 0.5f);
  nan_img.at(1, 1, 0) = std::nanf("");
  write_image(f.dir / "images/n.exr", nan_img);
  NR_EXPECT_THROW_MSG(
      load_blender_split(f.dir.write("transforms.json",
                                     "{\"fl_x\": 5, \"frames\": [{\"file_path\": \"images/n\", "
                                     "\"transform_matrix\": [[1,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,0,1]]}]}"),
                         "train"),
      InputError, "NaN");
}

}  // namespace
}  // namespace nrlab::datasets
