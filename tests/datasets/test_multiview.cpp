// The multi-view data every image method takes and the one evaluation routine of
// docs/evaluation.md: a data section is checked without loading images or rendering, loads
// the train and eval splits, and a method's rendered views are scored, timed and written the
// same way for every method.
// nrlab-test-labels: unit
#include <cmath>

#include "core/base/error.h"
#include "core/base/json.h"
#include "core/image/image_io.h"
#include "datasets/eval/view_evaluation.h"
#include "datasets/multiview/multiview.h"
#include "tests/testing/testing.h"

namespace nrlab::datasets {
namespace {

namespace fs = std::filesystem;

fs::path tiny() {
  return testing::source_dir() / "datasets/fixtures/tiny_object";
}

Config data_section(const std::string& yaml) {
  return Config::parse(yaml, "<test data>", "train");
}

TEST(MultiViewSource, AFolderIsCheckedWithoutImagesAndLoadsBothSplits) {
  const MultiViewSource source = MultiViewSource::read(data_section("path: " + tiny().string() + "\n"), "val");
  const MultiViewData d = source.load();
  EXPECT_EQ(d.train.frames.size(), 16u);
  EXPECT_EQ(d.eval.frames.size(), 2u);
  EXPECT_EQ(d.eval.split, "val");
  EXPECT_EQ(d.train.frames[0].rgb.width(), 32);
  EXPECT_NE(d.description().find("16 train / 2 val views, 32x32"), std::string::npos) << d.description();
}

TEST(MultiViewSource, BadSectionsNameTheProblem) {
  NR_EXPECT_THROW_MSG(MultiViewSource::read(data_section("{}"), "test"), ConfigError, "give data.path");
  NR_EXPECT_THROW_MSG(
      MultiViewSource::read(data_section("path: " + tiny().string() + "\ndataset: d.yaml\n"), "test"),
      ConfigError, "not both");
  NR_EXPECT_THROW_MSG(MultiViewSource::read(data_section("path: /nonexistent\n"), "test"), InputError,
                      "no transforms");
  NR_EXPECT_THROW_MSG(
      MultiViewSource::read(data_section("path: " + tiny().string() + "\nbackground: [2, 0, 0]\n"), "test"),
      ConfigError, "background");
  // A dataset config with an unknown key is found by the check, before anything renders.
  testing::ScratchDir dir;
  dir.write("d.yaml", "scene: builtin:cornell_box\ndataset: {cache: " + (dir / "cache").string() +
                          ", splts: {train: 2}}\n");
  NR_EXPECT_THROW_MSG(MultiViewSource::read(data_section("dataset: " + (dir / "d.yaml").string() + "\n"), "test"),
                      ConfigError, "splts");
  EXPECT_FALSE(fs::exists(dir / "cache"));
}

TEST(MultiViewSource, ADatasetConfigIsRenderedOnlyByThePrepareStep) {
  testing::ScratchDir dir;
  dir.write("d.yaml", "scene: builtin:cornell_box\nfilm: {resolution: [8, 8]}\nsampler: {spp: 1}\n"
                      "integrator: {type: path, max_depth: 1}\nthreads: 1\n"
                      "dataset: {cache: " + (dir / "cache").string() +
                          ", splits: {train: 2, val: 1, test: 1}, aovs: [], noise_ceiling: false,"
                          " cameras: {radius: 3}}\n");
  const MultiViewSource source = MultiViewSource::read(data_section("dataset: " + (dir / "d.yaml").string() + "\n"), "test");
  EXPECT_FALSE(fs::exists(dir / "cache")) << "reading must not render";
  NR_EXPECT_THROW_MSG(source.load(), InputError, "not rendered yet");
  source.prepare();
  const MultiViewData d = source.load();
  EXPECT_EQ(d.train.frames.size(), 2u);
  EXPECT_EQ(d.eval.frames.size(), 1u);
  EXPECT_EQ(d.root.parent_path(), dir / "cache");
}

TEST(FrameRay, PixelCentresLookThroughTheIntrinsics) {
  const MultiViewData d = MultiViewSource::read(data_section("path: " + tiny().string() + "\n"), "test").load();
  const DatasetFrame& f = d.eval.frames[0];
  // The principal point looks down the camera's -z axis; unit directions from the camera.
  const Ray centre = frame_ray(f, static_cast<float>(f.intrinsics.cx), static_cast<float>(f.intrinsics.cy));
  const Vec3f forward = normalize(f.world_from_camera.vector(Vec3f(0, 0, -1)));
  EXPECT_NEAR(dot(centre.d, forward), 1.f, 1e-6f);
  EXPECT_NEAR(length(centre.d), 1.f, 1e-6f);
  testing::expect_near(centre.o, f.world_from_camera.point(Vec3f(0.f)));
  // A pixel to the right leans towards the camera's +x; one below towards its -y.
  const Vec3f right = f.world_from_camera.vector(Vec3f(1, 0, 0));
  const Vec3f up = f.world_from_camera.vector(Vec3f(0, 1, 0));
  EXPECT_GT(dot(frame_ray(f, 31.5f, 16.f).d, right), 0.f);
  EXPECT_LT(dot(frame_ray(f, 16.f, 31.5f).d, up), 0.f);
}

TEST(EvaluateViews, ScoresTimesAndWritesEveryViewTheSameWayForAnyMethod) {
  const MultiViewData d = MultiViewSource::read(data_section("path: " + tiny().string() + "\n"), "test").load();
  testing::ScratchDir dir;
  // A "method" that renders the reference darkened by 0.1 everywhere: MSE 0.01, PSNR 20 dB.
  int calls = 0;
  auto render = [&](const DatasetFrame& f) {
    ++calls;
    RenderedView v{f.rgb, Image(f.rgb.width(), f.rgb.height(), 1, 2.f), Image(f.rgb.width(), f.rgb.height(), 1, 1.f)};
    for (float& x : v.color.values()) x = x >= 0.1f ? x - 0.1f : x + 0.1f;
    return v;
  };
  const ViewEvaluation e = evaluate_views(d.eval, 3, render, dir.path());
  EXPECT_EQ(calls, 3) << "max_views";
  auto metric = [&](const std::string& k) {
    for (const auto& [name, v] : e.metrics)
      if (name == k) return v;
    ADD_FAILURE() << "no metric " << k;
    return 0.0;
  };
  EXPECT_NEAR(metric("psnr"), 20.0, 1e-4);
  EXPECT_LT(metric("ssim"), 1.0);
  EXPECT_EQ(metric("views"), 3);
  EXPECT_GE(metric("seconds_per_view"), 0);
  for (const char* f : {"reconstruction.png", "reference.png", "error_map.png", "depth.exr",
                        "views/views.json", "views/r_002.png", "views/r_002_error.png",
                        "views/r_002_depth.exr", "views/r_002_depth.png"})
    EXPECT_TRUE(fs::exists(dir / f)) << f;
  EXPECT_FALSE(fs::exists(dir / "views/r_003.png"));
  const Json views = Json::parse_file((dir / "views/views.json").string());
  EXPECT_EQ(views.at("split").as_string(), "test");
  ASSERT_EQ(views.at("views").as_array().size(), 3u);
  EXPECT_NEAR(views.at("views").at(1).at("psnr").as_number(), 20.0, 1e-4);
  // The reference image written is the first view's image over the background (8-bit PNG).
  ReadOptions raw;
  raw.ldr_encoding = LdrEncoding::Raw;
  const Image ref = read_image(dir / "reference.png", raw).with_channels(3);
  const Image& truth = d.eval.frames[0].rgb;
  ASSERT_EQ(ref.values().size(), truth.values().size());
  for (size_t i = 0; i < ref.values().size(); ++i)
    ASSERT_NEAR(ref.values()[i], truth.values()[i], 0.5 / 255 + 1e-6) << i;
}

TEST(EvaluateViews, ImagesBelowTheSsimWindowReportNoSsim) {
  MultiViewSplit split;
  split.split = "test";
  DatasetFrame f;
  f.image_path = "tiny/r_000.png";
  f.rgb = Image(8, 8, 3, 0.5f);
  split.frames.push_back(f);
  const ViewEvaluation e =
      evaluate_views(split, 0, [](const DatasetFrame& fr) { return RenderedView{fr.rgb, {}, {}}; }, {});
  for (const auto& [name, v] : e.metrics) {
    EXPECT_NE(name, "ssim");
    if (name == "psnr") {
      EXPECT_TRUE(std::isinf(v)) << "identical images";
    }
  }
}

}  // namespace
}  // namespace nrlab::datasets
