// The photos -> COLMAP -> dataset pipeline without COLMAP's cost: the dataset writer on the
// fixture's model (poses normalized, splits, points), the pose comparison against a known
// similarity, COLMAP's version and option names read from its help (a stand-in `colmap`
// script that prints 3.13's FeatureExtraction.* names and fails the mapper the way COLMAP
// does), and the errors users meet. tests/scripts/test_colmap_cli.cpp runs the real COLMAP.
#include <sys/stat.h>

#include "core/base/error.h"
#include "core/base/fs.h"
#include "core/base/json.h"
#include "core/image/image.h"
#include "core/image/image_io.h"
#include "core/base/log.h"
#include "datasets/colmap/colmap_pipeline.h"
#include "datasets/colmap/pose_alignment.h"
#include "datasets/formats/colmap_dataset.h"
#include "datasets/multiview/multiview.h"
#include "tests/testing/testing.h"

namespace nrlab::datasets {
namespace {

namespace fs = std::filesystem;

/// The fixture's model with its camera made a pinhole (what image_undistorter writes), and a
/// small PNG for every image in `image_dir`.
ColmapModel pinhole_fixture(const fs::path& image_dir) {
  ColmapModel m = read_colmap_model(testing::source_dir() / "datasets/fixtures/colmap_tiny/binary");
  for (auto& [id, c] : m.cameras) {
    c.model = ColmapCameraModel::Pinhole;
    c.params.resize(4);
  }
  fs::create_directories(image_dir);
  for (const auto& [id, im] : m.images) {
    Image img(160, 120, 3);
    write_image(image_dir / im.name, img);
  }
  return m;
}

TEST(ColmapPipeline, VersionFromTheHelpText) {
  EXPECT_EQ(parse_colmap_version("COLMAP 3.8 -- Structure-from-Motion and Multi-View Stereo\n"), "3.8");
  EXPECT_EQ(parse_colmap_version("\nCOLMAP 3.13.0.dev0 -- Structure-from-Motion"), "3.13.0");
  EXPECT_EQ(parse_colmap_version("usage: something else"), "");
}

TEST(ColmapPipeline, TheDatasetHoldsNormalizedPosesSplitsAndPoints) {
  testing::ScratchDir dir;
  const fs::path out = dir / "ds";
  const ColmapModel m = pinhole_fixture(out / "images");
  const SceneNormalization n = normalize_scene(m);
  EXPECT_EQ(n.centre_from, "camera axes");
  write_colmap_dataset(m, out / "images", out, n, 3);
  LoadOptions lo;
  lo.load_images = false;
  const MultiViewSplit all = load_blender_split(out, "all");
  ASSERT_EQ(all.split, "all");
  ASSERT_EQ(all.frames.size(), 7u);
  const MultiViewSplit train = load_blender_split(out, "train", lo);
  const MultiViewSplit test = load_blender_split(out, "test", lo);
  // Images in name order r_000 ... r_006: the test views are the 1st, 4th and 7th.
  ASSERT_EQ(test.frames.size(), 3u);
  EXPECT_EQ(train.frames.size(), 4u);
  EXPECT_EQ(test.frames[0].image_path.filename(), "r_000.png");
  EXPECT_EQ(test.frames[1].image_path.filename(), "r_003.png");
  EXPECT_EQ(test.frames[2].image_path.filename(), "r_006.png");
  EXPECT_TRUE(fs::exists(out / "transforms_val.json"));
  // Every frame: the COLMAP pose, moved and scaled into the box; the pinhole intrinsics.
  for (const DatasetFrame& f : all.frames) {
    const ColmapImage* im = nullptr;
    for (const auto& [id, i] : m.images)
      if (i.name == f.image_path.filename()) im = &i;
    ASSERT_NE(im, nullptr);
    const Eigen::Vector3d c = n.scale * (im->centre() - n.centre);
    const Matrix4& w = f.world_from_camera.matrix();
    for (int r = 0; r < 3; ++r) {
      EXPECT_NEAR(w.m[r][3], c[r], 1e-5);
      for (int k = 0; k < 3; ++k) EXPECT_NEAR(w.m[r][k], world_from_camera_gl(*im).matrix().m[r][k], 1e-6);
    }
    const ColmapCamera& cam = m.cameras.at(im->camera_id);
    EXPECT_DOUBLE_EQ(f.intrinsics.fx, cam.fx());
    EXPECT_DOUBLE_EQ(f.intrinsics.cy, cam.cy());
    EXPECT_EQ(f.intrinsics.width, 160);
  }
  // The points, in the same frame: 90% of them inside the unit sphere.
  const std::string ply = read_file(out / "points3D.ply");
  EXPECT_NE(ply.find("element vertex 280\n"), std::string::npos);
  // No test views asked for: no test file.
  const fs::path out2 = dir / "ds2";
  const ColmapModel m2 = pinhole_fixture(out2 / "images");
  write_colmap_dataset(m2, out2 / "images", out2, n, 0);
  EXPECT_FALSE(fs::exists(out2 / "transforms_test.json"));
  EXPECT_EQ(load_blender_split(out2, "train", lo).frames.size(), 7u);
  // A distorted camera cannot be written as a pinhole dataset.
  ColmapModel distorted = read_colmap_model(testing::source_dir() / "datasets/fixtures/colmap_tiny/text");
  NR_EXPECT_THROW_MSG(write_colmap_dataset(distorted, out2 / "images", out2, n, 0), InputError, "undistort");
}

TEST(ColmapFolder, AnUndistortedProjectLoadsLikeTheDatasetNrlabColmapWrites) {
  // The layout image_undistorter writes (and 3DGS's convert.py leaves): images/, sparse/N/.
  testing::ScratchDir dir;
  const fs::path project = dir / "project";
  const ColmapModel m = pinhole_fixture(project / "images");
  write_colmap_model_binary(m, project / "sparse" / "1");
  ColmapModel small = m;
  while (small.images.size() > 2) small.images.erase(small.images.begin());
  small.points.clear();
  write_colmap_model_text(small, project / "sparse" / "0");
  ASSERT_TRUE(is_colmap_folder(project));
  EXPECT_FALSE(is_colmap_folder(dir / "nothing"));
  LoadOptions lo;
  lo.load_images = false;
  const MultiViewSplit train = load_colmap_split(project, "train", lo);
  const MultiViewSplit test = load_colmap_split(project, "test", lo);
  EXPECT_EQ(train.frames.size(), 6u) << "the largest model (sparse/1) is read";
  ASSERT_EQ(test.frames.size(), 1u);
  EXPECT_EQ(test.frames[0].image_path.filename(), "r_000.png");
  EXPECT_EQ(load_colmap_split(project, "all", lo).frames.size(), 7u);
  // The same cameras as the dataset `nrlab colmap` writes from that model.
  const fs::path ds = dir / "ds";
  const ColmapModel again = pinhole_fixture(ds / "images");
  write_colmap_dataset(again, ds / "images", ds, normalize_scene(again), 8);
  const MultiViewSplit written = load_blender_split(ds, "train", lo);
  ASSERT_EQ(written.frames.size(), train.frames.size());
  for (size_t i = 0; i < train.frames.size(); ++i) {
    EXPECT_EQ(written.frames[i].image_path.filename(), train.frames[i].image_path.filename());
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 4; ++c)
        EXPECT_NEAR(written.frames[i].world_from_camera.matrix().m[r][c],
                    train.frames[i].world_from_camera.matrix().m[r][c], 1e-6);
    EXPECT_EQ(written.frames[i].intrinsics.fx, train.frames[i].intrinsics.fx);
  }
  // A method's data section takes the folder as it is, pixels and all.
  const MultiViewData d =
      MultiViewSource::read(Config::parse("path: " + project.string() + "\n", "<test data>", "train"), "test").load();
  EXPECT_EQ(d.train.frames.size(), 6u);
  EXPECT_EQ(d.eval.frames.size(), 1u);
  EXPECT_EQ(d.train.frames[0].rgb.width(), 160);
  // Distorted cameras and missing images are errors that say what to do.
  const fs::path distorted = dir / "distorted";
  fs::create_directories(distorted / "images");
  fs::copy(testing::source_dir() / "datasets/fixtures/colmap_tiny/text", distorted / "sparse");
  NR_EXPECT_THROW_MSG(load_colmap_split(distorted, "train", lo), InputError, "OPENCV with distortion");
  fs::remove(project / "images" / "r_003.png");
  NR_EXPECT_THROW_MSG(load_colmap_split(project, "train", lo), InputError, "r_003.png' not found");
  NR_EXPECT_THROW_MSG(load_colmap_split(project, "holdout", lo), InputError, "no split 'holdout'");
}

std::vector<DatasetFrame> ring_frames(int n) {
  std::vector<DatasetFrame> frames;
  for (int i = 0; i < n; ++i) {
    const float a = 2 * kPi * static_cast<float>(i) / static_cast<float>(n);
    DatasetFrame f;
    f.image_path = format("train/r_{:03}.png", i);
    f.world_from_camera = Transform::look_at({4 * std::cos(a), 1.0f + 0.3f * std::sin(3 * a), 4 * std::sin(a)},
                                             {0, 0, 0}, {0, 1, 0});
    f.intrinsics.fx = f.intrinsics.fy = 300;
    frames.push_back(f);
  }
  return frames;
}

TEST(PoseComparison, RecoversAKnownSimilarityAndMeasuresWhatIsLeft) {
  const std::vector<DatasetFrame> reference = ring_frames(12);
  // The estimate: the reference seen through a similarity (COLMAP's arbitrary frame).
  Similarity truth;
  truth.scale = 0.37;
  truth.rotation = Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  truth.translation = Eigen::Vector3d(3, -1, 2);
  std::vector<DatasetFrame> estimate;
  for (const DatasetFrame& f : reference) {
    DatasetFrame e = f;
    e.image_path = "images" / f.image_path.filename();
    e.world_from_camera = truth.apply(f.world_from_camera);
    e.intrinsics.fx = 303;  // 1% focal error
    estimate.push_back(e);
  }
  PoseComparison c = compare_poses(estimate, reference);
  EXPECT_EQ(c.matched, 12);
  EXPECT_TRUE(c.unmatched.empty());
  EXPECT_NEAR(c.reference_from_estimate.scale, 1 / 0.37, 1e-4);
  EXPECT_NEAR(c.camera_radius, std::sqrt(16.0 + 1.0), 0.2);
  EXPECT_LT(c.position_rms_fraction, 1e-5);
  EXPECT_LT(c.rotation_error_max_deg, 0.01);
  EXPECT_NEAR(c.focal_error_mean_percent, 1.0, 1e-9);
  // The inverse maps the reference into the estimate's frame.
  const Transform back = c.reference_from_estimate.inverse().apply(reference[3].world_from_camera);
  for (int r = 0; r < 3; ++r)
    EXPECT_NEAR(back.matrix().m[r][3], estimate[3].world_from_camera.matrix().m[r][3], 1e-4);
  // One camera displaced by 0.1 (2.4% of the radius) and turned by 2 degrees.
  estimate[5].world_from_camera =
      truth.apply(Transform::translate({0.1f, 0, 0}) * reference[5].world_from_camera *
                  Transform::rotate(2, {0, 1, 0}));
  estimate.pop_back();  // and one without an estimate
  c = compare_poses(estimate, reference);
  EXPECT_EQ(c.matched, 11);
  EXPECT_EQ(c.unmatched, std::vector<std::string>{"r_011.png"});
  EXPECT_GT(c.position_rms_fraction, 0.003);
  EXPECT_LT(c.position_rms_fraction, 0.01);
  EXPECT_NEAR(c.rotation_error_max_deg, 2, 0.1);
  estimate.resize(2);
  NR_EXPECT_THROW_MSG(compare_poses(estimate, reference), InputError, "at least 3");
}

/// A stand-in for COLMAP: prints `help` for `-h`, records every call, creates the database
/// file, and fails the mapper the way COLMAP does when no pair of images matches.
fs::path fake_colmap(const testing::ScratchDir& dir, const std::string& help) {
  const fs::path script = dir.write(
      "colmap",
      "#!/bin/sh\n"
      "echo \"$@\" >> '" + (dir / "calls.txt").string() + "'\n"
      "for a in \"$@\"; do if [ \"$a\" = -h ]; then cat <<'HELP'\n" + help + "\nHELP\nexit 0; fi; done\n"
      "case \"$1\" in\n"
      "  feature_extractor) echo 'Processed file [1/3]'; echo 'Processed file [3/3]' ;;\n"
      "  exhaustive_matcher|sequential_matcher) echo 'Matching block [1/1, 1/1]' ;;\n"
      "  mapper) echo '  => No good initial image pair found.'; echo 'ERROR: failed to create sparse model'; exit 1 ;;\n"
      "esac\n");
  chmod(script.c_str(), 0755);
  return script;
}

/// A stand-in for a COLMAP run that succeeds: the mapper writes the models in `models/N`
/// (a split reconstruction), the undistorter copies `undistorted/` (sparse/ and images/).
fs::path fake_colmap_that_works(const testing::ScratchDir& dir) {
  const fs::path script = dir.write(
      "colmap-ok",
      "#!/bin/sh\n"
      "echo \"$@\" >> '" + (dir / "calls.txt").string() + "'\n"
      "for a in \"$@\"; do if [ \"$a\" = -h ]; then echo 'COLMAP 3.8 -- fake'; echo '  --SiftExtraction.use_gpu arg'; "
      "echo '  --SiftMatching.use_gpu arg'; exit 0; fi; done\n"
      "out=''; prev=''\n"
      "for a in \"$@\"; do [ \"$prev\" = --output_path ] && out=\"$a\"; prev=\"$a\"; done\n"
      "case \"$1\" in\n"
      "  mapper) cp -r '" + (dir / "models").string() + "'/* \"$out\"/ ;;\n"
      "  image_undistorter) mkdir -p \"$out\"; cp -r '" + (dir / "undistorted").string() + "'/* \"$out\"/ ;;\n"
      "esac\n");
  chmod(script.c_str(), 0755);
  return script;
}

ColmapPipelineOptions photo_set(const testing::ScratchDir& dir, int n) {
  ColmapPipelineOptions o;
  o.images = dir / "photos";
  fs::create_directories(o.images);
  for (int i = 0; i < n; ++i)  // (the last one in a subfolder, which COLMAP reads too)
    dir.write(format(i + 1 < n ? "photos/p{}.jpg" : "photos/more/p{}.JPG", i), "not really a JPEG");
  dir.write("photos/notes.txt", "ignored");
  o.out = dir / "ds";
  o.progress = false;
  return o;
}

TEST(ColmapPipeline, OptionNamesComeFromTheInstalledCOLMAPsHelp) {
  testing::ScratchDir dir;
  set_log_level(LogLevel::Warn);
  ColmapPipelineOptions o = photo_set(dir, 3);
  // COLMAP 3.13 renamed SiftExtraction.* / SiftMatching.* to FeatureExtraction.* / FeatureMatching.*.
  o.colmap = fake_colmap(dir,
                         "COLMAP 3.13.0 -- Structure-from-Motion and Multi-View Stereo\n"
                         "  --FeatureExtraction.use_gpu arg (=1)\n  --FeatureExtraction.num_threads arg (=-1)\n"
                         "  --FeatureMatching.use_gpu arg (=1)\n  --FeatureMatching.num_threads arg (=-1)")
                 .string();
  o.threads = 2;
  NR_EXPECT_THROW_MSG(run_colmap_pipeline(o), InputError, "no good initial image pair");
  set_log_level(LogLevel::Info);
  const std::string calls = read_file(dir / "calls.txt");
  EXPECT_NE(calls.find("feature_extractor --database_path"), std::string::npos) << calls;
  EXPECT_NE(calls.find("--ImageReader.camera_model SIMPLE_RADIAL --ImageReader.single_camera 1"), std::string::npos);
  EXPECT_NE(calls.find("--FeatureExtraction.use_gpu 0 --FeatureExtraction.num_threads 2"), std::string::npos);
  EXPECT_NE(calls.find("exhaustive_matcher --database_path"), std::string::npos);
  EXPECT_NE(calls.find("--FeatureMatching.use_gpu 0 --FeatureMatching.num_threads 2"), std::string::npos);
  EXPECT_EQ(calls.find("SiftExtraction"), std::string::npos);
  EXPECT_NE(calls.find("mapper --database_path"), std::string::npos);
  // Nothing half-written: no dataset, and the logs kept where the error says.
  EXPECT_FALSE(fs::exists(o.out));
  EXPECT_TRUE(fs::exists(dir / "ds.failed" / "colmap" / "logs" / "mapper.log"));
  try {
    run_colmap_pipeline(o);
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find((dir / "ds.failed" / "colmap" / "logs" / "mapper.log").string()),
              std::string::npos)
        << e.what();
    EXPECT_NE(std::string(e.what()).find("more overlap"), std::string::npos);
  }
  // COLMAP 3.8's names, and the sequential matcher.
  fs::remove(dir / "calls.txt");
  o.colmap = fake_colmap(dir, "COLMAP 3.8 -- Structure-from-Motion\n  --SiftExtraction.use_gpu arg (=1)\n"
                              "  --SiftMatching.use_gpu arg (=1)")
                 .string();
  o.matcher = "sequential";
  o.threads = 0;
  NR_EXPECT_THROW_MSG(run_colmap_pipeline(o), InputError, "no good initial image pair");
  const std::string calls38 = read_file(dir / "calls.txt");
  EXPECT_NE(calls38.find("--SiftExtraction.use_gpu 0"), std::string::npos) << calls38;
  EXPECT_NE(calls38.find("sequential_matcher --database_path"), std::string::npos);
  EXPECT_NE(calls38.find("--SiftMatching.use_gpu 0"), std::string::npos);
  EXPECT_EQ(calls38.find("num_threads"), std::string::npos) << "options this build does not list are left out";
}

TEST(ColmapPipeline, KeepsTheLargestModelAndWarnsWhenFewRegister) {
  testing::ScratchDir dir;
  ColmapPipelineOptions o = photo_set(dir, 10);
  // Two models, as a split reconstruction leaves them: 0 holds 3 images, 1 holds 7.
  ColmapModel big = pinhole_fixture(dir / "undistorted" / "images");
  write_colmap_model_binary(big, dir / "undistorted" / "sparse");
  write_colmap_model_binary(big, dir / "models" / "1");
  ColmapModel small = big;
  small.points.clear();
  while (small.images.size() > 3) small.images.erase(small.images.begin());
  write_colmap_model_binary(small, dir / "models" / "0");
  o.colmap = fake_colmap_that_works(dir).string();
  testing::LogCapture logs;
  const ColmapPipelineResult r = run_colmap_pipeline(o);
  EXPECT_EQ(r.colmap_version, "3.8");
  EXPECT_EQ(r.total_images, 10);
  EXPECT_EQ(r.models, 2);
  EXPECT_EQ(r.registered_images, 7);
  EXPECT_EQ(r.points, 280u);
  ASSERT_EQ(r.warnings.size(), 1u);
  EXPECT_NE(r.warnings[0].find("only 7 of 10 images (70%) registered"), std::string::npos) << r.warnings[0];
  EXPECT_NE(r.warnings[0].find("the largest is kept"), std::string::npos);
  EXPECT_EQ(logs.count("only 7 of 10"), 1u);
  const std::string calls = read_file(dir / "calls.txt");
  EXPECT_NE(calls.find("--input_path " + (fs::absolute(o.out).parent_path() / "").string()), std::string::npos);
  EXPECT_NE(calls.find("/colmap/sparse/1 --output_path"), std::string::npos) << calls;
  // The dataset: complete, where asked, COLMAP's workspace and logs inside it.
  ASSERT_EQ(r.dataset, fs::absolute(o.out).lexically_normal());
  const Json info = Json::parse_file((o.out / "colmap.json").string());
  EXPECT_EQ(info.at("model_kept").as_string(), "1");
  EXPECT_EQ(info.at("registered_images").as_int(), 7);
  EXPECT_EQ(info.at("stages").as_array().size(), 4u);
  for (const auto& s : r.stages) EXPECT_TRUE(fs::exists(s.log)) << s.log;
  LoadOptions lo;
  lo.load_images = false;
  EXPECT_EQ(load_blender_split(o.out, "train", lo).frames.size(), 6u);
  EXPECT_EQ(load_blender_split(o.out, "test", lo).frames.size(), 1u);
  EXPECT_TRUE(fs::exists(o.out / "images" / "r_003.png"));
  for (const auto& e : fs::directory_iterator(dir.path()))
    EXPECT_EQ(e.path().filename().string().find(".ds.tmp"), std::string::npos) << "a temporary folder is left";
  // Running again replaces the earlier dataset (it holds colmap.json).
  EXPECT_EQ(run_colmap_pipeline(o).registered_images, 7);
}

TEST(ColmapPipeline, BadInputsAreClearErrors) {
  testing::ScratchDir dir;
  ColmapPipelineOptions o = photo_set(dir, 3);
  o.colmap = (dir / "no-such-colmap").string();
  NR_EXPECT_THROW_MSG(run_colmap_pipeline(o), InputError, "COLMAP is not installed");
  EXPECT_FALSE(fs::exists(o.out));
  o.colmap = "colmap";
  o.matcher = "vocab_tree";
  NR_EXPECT_THROW_MSG(run_colmap_pipeline(o), ConfigError, "expected exhaustive or sequential");
  o.matcher = "exhaustive";
  o.camera_model = "OPENCV_FISHEYE";
  NR_EXPECT_THROW_MSG(run_colmap_pipeline(o), ConfigError, "camera model 'OPENCV_FISHEYE'");
  o.camera_model = "PINHOLE";
  o.test_every = 1;
  NR_EXPECT_THROW_MSG(run_colmap_pipeline(o), ConfigError, "1 leaves nothing to train on");
  o.test_every = 8;
  fs::create_directories(o.out);
  dir.write("ds/precious.txt", "a user's file");
  NR_EXPECT_THROW_MSG(run_colmap_pipeline(o), InputError, "is not an `nrlab colmap` dataset");
  EXPECT_TRUE(fs::exists(dir / "ds" / "precious.txt"));
  ColmapPipelineOptions one = photo_set(dir, 1);
  one.images = dir / "photos1";
  fs::create_directories(one.images);
  dir.write("photos1/only.png", "x");
  NR_EXPECT_THROW_MSG(run_colmap_pipeline(one), InputError, "needs at least 2");
  one.images = dir / "nothing-here";
  NR_EXPECT_THROW_MSG(run_colmap_pipeline(one), InputError, "not a folder of images");
}

}  // namespace
}  // namespace nrlab::datasets
