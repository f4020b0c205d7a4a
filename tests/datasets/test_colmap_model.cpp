// COLMAP models: the checked-in fixture (written by COLMAP 3.8 itself, text and binary) reads
// the same both ways and its points reproject to its keypoints with COLMAP's own stored errors;
// each camera model against hand-computed values and OpenCV's undistortion; the change of axes
// between COLMAP and the framework; scene normalization; and every kind of bad file.
#include <fstream>

#include "core/base/error.h"
#include "core/base/fs.h"
#include "core/sampling/pcg32.h"
#include "datasets/formats/colmap_model.h"
#include "tests/testing/testing.h"

namespace nrlab::datasets {
namespace {

namespace fs = std::filesystem;

fs::path fixture(const char* format) {
  return testing::source_dir() / "datasets/fixtures/colmap_tiny" / format;
}

ColmapCamera camera(ColmapCameraModel model, std::vector<double> params) {
  ColmapCamera c;
  c.id = 1;
  c.model = model;
  c.width = 640;
  c.height = 480;
  c.params = std::move(params);
  return c;
}

TEST(ColmapModel, TextAndBinaryOfTheFixtureAreTheSameModel) {
  const ColmapModel t = read_colmap_model(fixture("text"));
  const ColmapModel b = read_colmap_model(fixture("binary"));
  EXPECT_FALSE(t.binary);
  EXPECT_TRUE(b.binary);
  EXPECT_EQ(t.description(), "1 cameras, 7 images, 280 points (text)");
  ASSERT_EQ(t.cameras.size(), b.cameras.size());
  for (const auto& [id, c] : t.cameras) {
    const ColmapCamera& o = b.cameras.at(id);
    EXPECT_EQ(c.model, o.model);
    EXPECT_EQ(c.width, o.width);
    EXPECT_EQ(c.height, o.height);
    EXPECT_EQ(c.params, o.params) << "COLMAP writes text with 17 digits: the same doubles";
  }
  EXPECT_EQ(t.cameras.at(1).model, ColmapCameraModel::OpenCv);
  ASSERT_EQ(t.images.size(), b.images.size());
  for (const auto& [id, im] : t.images) {
    const ColmapImage& o = b.images.at(id);
    EXPECT_EQ(im.name, o.name);
    EXPECT_EQ(im.camera_id, o.camera_id);
    EXPECT_TRUE(im.camera_from_world_rotation.coeffs() == o.camera_from_world_rotation.coeffs());
    EXPECT_TRUE(im.camera_from_world_translation == o.camera_from_world_translation);
    EXPECT_EQ(im.xys, o.xys);
    EXPECT_EQ(im.point3d_ids, o.point3d_ids);
  }
  ASSERT_EQ(t.points.size(), b.points.size());
  for (const auto& [id, p] : t.points) {
    const ColmapPoint& o = b.points.at(id);
    EXPECT_TRUE(p.xyz == o.xyz);
    EXPECT_EQ(p.rgb, o.rgb);
    EXPECT_EQ(p.error, o.error);
    ASSERT_EQ(p.track.size(), o.track.size());
    for (size_t k = 0; k < p.track.size(); ++k) {
      EXPECT_EQ(p.track[k].image_id, o.track[k].image_id);
      EXPECT_EQ(p.track[k].point2d_index, o.track[k].point2d_index);
    }
  }
}

TEST(ColmapModel, FixturePointsReprojectWithCOLMAPsOwnErrors) {
  // COLMAP stores each point's mean reprojection error over its track; projecting with our
  // camera model (OPENCV with the distortion COLMAP estimated) must give the same numbers.
  const ColmapModel m = read_colmap_model(fixture("binary"));
  double total = 0;
  int64_t n = 0;
  for (const auto& [id, p] : m.points) {
    ASSERT_GE(p.track.size(), 2u);
    double sum = 0;
    for (const auto& e : p.track) {
      const double err = reprojection_error(m, p, e);
      ASSERT_TRUE(std::isfinite(err));
      sum += err;
      // The keypoint refers back to this point.
      EXPECT_EQ(m.images.at(e.image_id).point3d_ids.at(e.point2d_index), static_cast<int64_t>(id));
    }
    const double mean = sum / static_cast<double>(p.track.size());
    EXPECT_NEAR(mean, p.error, 1e-6) << "point " << id;
    total += mean;
    ++n;
  }
  // `colmap model_analyzer` printed "Mean reprojection error: 0.204111px" for this model (the
  // mean over points of their mean over the track).
  EXPECT_NEAR(total / static_cast<double>(n), 0.204111, 5e-7);
}

TEST(ColmapCamera, ProjectionOfEachModelByHand) {
  const Eigen::Vector3d p(0.2, -0.1, 2.0);  // u = 0.1, v = -0.05, r^2 = 0.0125
  const double u = 0.1, v = -0.05, r2 = 0.0125;
  struct Case {
    ColmapCamera cam;
    double x, y;
  };
  const double k = 0.1, k1 = 0.1, k2 = -0.02, p1 = 0.001, p2 = -0.002;
  const double radial1 = k * r2, radial2 = k1 * r2 + k2 * r2 * r2;
  const std::vector<Case> cases = {
      {camera(ColmapCameraModel::SimplePinhole, {500, 320, 240}), 500 * u + 320, 500 * v + 240},
      {camera(ColmapCameraModel::Pinhole, {500, 510, 320, 240}), 500 * u + 320, 510 * v + 240},
      {camera(ColmapCameraModel::SimpleRadial, {500, 320, 240, k}), 500 * u * (1 + radial1) + 320,
       500 * v * (1 + radial1) + 240},
      {camera(ColmapCameraModel::Radial, {500, 320, 240, k1, k2}), 500 * u * (1 + radial2) + 320,
       500 * v * (1 + radial2) + 240},
      {camera(ColmapCameraModel::OpenCv, {500, 510, 320, 240, k1, k2, p1, p2}),
       500 * (u * (1 + radial2) + 2 * p1 * u * v + p2 * (r2 + 2 * u * u)) + 320,
       510 * (v * (1 + radial2) + 2 * p2 * u * v + p1 * (r2 + 2 * v * v)) + 240},
  };
  for (const auto& c : cases) {
    SCOPED_TRACE(colmap_model_name(static_cast<int>(c.cam.model)));
    const Eigen::Vector2d px = c.cam.project(p);
    EXPECT_NEAR(px.x(), c.x, 1e-10);
    EXPECT_NEAR(px.y(), c.y, 1e-10);
    // OpenCV's undistortion inverts it: back to (x / z, y / z).
    const Eigen::Vector2d n = c.cam.unproject(px);
    EXPECT_NEAR(n.x(), u, 1e-9);
    EXPECT_NEAR(n.y(), v, 1e-9);
  }
  // Behind the camera: no pixel.
  EXPECT_TRUE(std::isnan(cases[0].cam.project({0, 0, -1}).x()));
  EXPECT_TRUE(std::isnan(cases[0].cam.project({0, 0, 0}).x()));
}

TEST(ColmapCamera, UndistortionInvertsProjectionOverTheWholeImage) {
  const ColmapCamera cam = camera(ColmapCameraModel::OpenCv, {400, 410, 322, 238, -0.25, 0.08, 0.002, -0.001});
  for (int y = 0; y <= 480; y += 60)
    for (int x = 0; x <= 640; x += 80) {
      const Eigen::Vector2d n = cam.unproject({x, y});
      const Eigen::Vector2d back = cam.project({n.x(), n.y(), 1});
      EXPECT_NEAR(back.x(), x, 1e-6);
      EXPECT_NEAR(back.y(), y, 1e-6);
    }
}

TEST(ColmapCamera, PinholeIntrinsicsOnlyWithoutDistortion) {
  const Intrinsics k = camera(ColmapCameraModel::Pinhole, {500, 510, 320, 241}).pinhole();
  EXPECT_EQ(k.fx, 500);
  EXPECT_EQ(k.fy, 510);
  EXPECT_EQ(k.cx, 320);
  EXPECT_EQ(k.cy, 241);
  EXPECT_EQ(k.width, 640);
  EXPECT_EQ(k.height, 480);
  // A radial model with k = 0 is a pinhole.
  EXPECT_EQ(camera(ColmapCameraModel::SimpleRadial, {500, 320, 240, 0}).pinhole().fy, 500);
  NR_EXPECT_THROW_MSG(camera(ColmapCameraModel::Radial, {500, 320, 240, 0.1, 0}).pinhole(), InputError,
                      "undistort");
}

TEST(ColmapConversion, FrameworkToColmapToFrameworkIsTheIdentity) {
  const Transform world_from_camera =
      Transform::look_at({1.5f, 2.f, -3.f}, {0.2f, 0.1f, 0.3f}, {0, 1, 0});
  ColmapImage im;
  set_camera_from_world(world_from_camera, im);
  EXPECT_NEAR(im.camera_from_world_rotation.norm(), 1, 1e-12);
  const Transform back = world_from_camera_gl(im);
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c)
      EXPECT_NEAR(back.matrix().m[r][c], world_from_camera.matrix().m[r][c], 1e-6) << r << "," << c;
  // The camera centre is where the framework put it; the target lies straight ahead (+z in
  // OpenCV axes) and a point above the target (world +y, camera up) has a smaller pixel y.
  EXPECT_NEAR((im.centre() - Eigen::Vector3d(1.5, 2, -3)).norm(), 0, 1e-6);
  const Eigen::Vector3d ahead = im.to_camera({0.2, 0.1, 0.3});
  EXPECT_NEAR(ahead.x(), 0, 1e-6);
  EXPECT_NEAR(ahead.y(), 0, 1e-6);
  EXPECT_GT(ahead.z(), 0);
  const ColmapCamera cam = camera(ColmapCameraModel::SimplePinhole, {500, 320, 240});
  EXPECT_LT(cam.project(im.to_camera({0.2, 0.6, 0.3})).y(), 240);
  // And COLMAP -> framework -> COLMAP, from the fixture's poses.
  const ColmapModel m = read_colmap_model(fixture("text"));
  for (const auto& [id, image] : m.images) {
    ColmapImage again;
    set_camera_from_world(world_from_camera_gl(image), again);
    EXPECT_LT(again.camera_from_world_rotation.angularDistance(image.camera_from_world_rotation), 1e-6);
    EXPECT_LT((again.camera_from_world_translation - image.camera_from_world_translation).norm(), 1e-5);
  }
}

TEST(ColmapConversion, NormalizationCentresAnObjectCaptureDespiteOutliers) {
  // 24 cameras on a ring of radius 5 around (1, 2, 3), looking at it; points on a sphere of
  // radius 1 there, plus 5% outliers 1000 units away.
  ColmapModel m;
  m.cameras[1] = camera(ColmapCameraModel::SimplePinhole, {500, 320, 240});
  const Eigen::Vector3d centre(1, 2, 3);
  for (int i = 0; i < 24; ++i) {
    const double a = 2 * kPi * i / 24;
    const Eigen::Vector3d eye = centre + Eigen::Vector3d(5 * std::cos(a), 1.5, 5 * std::sin(a));
    ColmapImage im;
    im.id = static_cast<uint32_t>(i + 1);
    im.camera_id = 1;
    set_camera_from_world(Transform::look_at({float(eye.x()), float(eye.y()), float(eye.z())},
                                             {1, 2, 3}, {0, 1, 0}),
                          im);
    m.images[im.id] = im;
  }
  Pcg32 rng(5, 1);
  for (uint64_t i = 0; i < 400; ++i) {
    ColmapPoint p;
    p.id = i;
    Eigen::Vector3d d(rng.next_float() - 0.5, rng.next_float() - 0.5, rng.next_float() - 0.5);
    p.xyz = centre + d.normalized() * (i % 20 == 0 ? 1000.0 : 1.0);
    m.points[i] = p;
  }
  const SceneNormalization n = normalize_scene(m);
  EXPECT_EQ(n.centre_from, "camera axes");
  EXPECT_LT((n.centre - centre).norm(), 1e-4);
  EXPECT_NEAR(n.scale, 1.0, 1e-6) << "the outliers (5%) stay beyond the 90th percentile";
  EXPECT_NEAR(n.camera_radius, std::sqrt(25 + 1.5 * 1.5), 1e-4);
}

TEST(ColmapConversion, ForwardFacingCapturesCentreOnThePoints) {
  // Cameras side by side, all looking down +z (OpenCV axes): the axes never meet.
  ColmapModel m;
  m.cameras[1] = camera(ColmapCameraModel::SimplePinhole, {500, 320, 240});
  for (int i = 0; i < 8; ++i) {
    ColmapImage im;
    im.id = static_cast<uint32_t>(i + 1);
    im.camera_id = 1;
    im.camera_from_world_translation = Eigen::Vector3d(-0.1 * i, 0, 0);
    m.images[im.id] = im;
  }
  for (uint64_t i = 0; i < 101; ++i) {
    ColmapPoint p;
    p.id = i;
    p.xyz = Eigen::Vector3d(0.01 * double(i) - 0.5, 0.2, 10 + 0.02 * double(i));
    m.points[i] = p;
  }
  const SceneNormalization n = normalize_scene(m);
  EXPECT_EQ(n.centre_from, "points");
  EXPECT_NEAR(n.centre.x(), 0, 1e-12);
  EXPECT_NEAR(n.centre.z(), 11, 1e-12);
}

// --- Bad files ------------------------------------------------------------------------------

/// A copy of the fixture in `format` with one file replaced by `content`.
fs::path broken_copy(const testing::ScratchDir& dir, const char* format, const std::string& file,
                     const std::string& content) {
  const fs::path out = dir / format;
  fs::create_directories(out);
  for (const auto& e : fs::directory_iterator(fixture(format)))
    fs::copy_file(e.path(), out / e.path().filename(), fs::copy_options::overwrite_existing);
  write_file_atomic(out / file, content);
  return out;
}

TEST(ColmapModel, TruncatedBinaryFilesAreErrorsNeverCrashes) {
  testing::ScratchDir dir;
  for (const char* file : {"cameras.bin", "images.bin", "points3D.bin"}) {
    const std::string full = read_file(fixture("binary") / file);
    for (size_t len : {size_t(0), size_t(4), size_t(8), size_t(13), full.size() / 3, full.size() / 2,
                       full.size() - 1}) {
      SCOPED_TRACE(std::string(file) + " cut to " + std::to_string(len));
      const fs::path d = broken_copy(dir, "binary", file, full.substr(0, len));
      NR_EXPECT_THROW_MSG(read_colmap_model(d), InputError, file);
    }
    // Bytes after the last record.
    const fs::path d = broken_copy(dir, "binary", file, full + "xx");
    NR_EXPECT_THROW_MSG(read_colmap_model(d), InputError, "after the last record");
  }
  // A count far beyond the file's size.
  std::string cams = read_file(fixture("binary") / "cameras.bin");
  cams[7] = '\x7f';
  NR_EXPECT_THROW_MSG(read_colmap_model(broken_copy(dir, "binary", "cameras.bin", cams)), InputError,
                      "more than the");
}

TEST(ColmapModel, UnknownAndUnsupportedCameraModels) {
  testing::ScratchDir dir;
  std::string cams = read_file(fixture("binary") / "cameras.bin");
  cams[12] = 42;  // the model id of camera 1 (after the count and the id)
  NR_EXPECT_THROW_MSG(read_colmap_model(broken_copy(dir, "binary", "cameras.bin", cams)), InputError,
                      "unknown camera model id 42");
  cams[12] = 5;
  NR_EXPECT_THROW_MSG(read_colmap_model(broken_copy(dir, "binary", "cameras.bin", cams)), InputError,
                      "OPENCV_FISHEYE (id 5) is not supported");
  const std::string header = "# a comment\n\n";
  NR_EXPECT_THROW_MSG(read_colmap_model(broken_copy(dir, "text", "cameras.txt",
                                                    header + "1 FOV 160 120 100 100 80 60 0.1\n")),
                      InputError, "FOV (id 7) is not supported");
  NR_EXPECT_THROW_MSG(
      read_colmap_model(broken_copy(dir, "text", "cameras.txt", header + "1 PINHOL 160 120 1 1 1 1\n")),
      InputError, "unknown camera model 'PINHOL'");
  NR_EXPECT_THROW_MSG(
      read_colmap_model(broken_copy(dir, "text", "cameras.txt", header + "1 PINHOLE 160 120 100 100 80\n")),
      InputError, "PINHOLE takes 4 parameters, the line has 3");
  // The line number of the bad record.
  NR_EXPECT_THROW_MSG(
      read_colmap_model(broken_copy(dir, "text", "cameras.txt", header + "1 PINHOLE 160 120 100 nan 80 60\n")),
      InputError, "cameras.txt:3");
}

TEST(ColmapModel, BrokenReferencesAndValuesNameTheFileAndRecord) {
  testing::ScratchDir dir;
  // An image whose camera is not in the model.
  NR_EXPECT_THROW_MSG(
      read_colmap_model(broken_copy(dir, "text", "cameras.txt", "2 PINHOLE 160 120 100 100 80 60\n")),
      InputError, "names camera 1, which cameras.txt does not hold");
  // NaN in a pose; a quaternion that is not a rotation; a cut-off keypoint triple.
  const std::string cams = "1 PINHOLE 160 120 100 100 80 60\n";
  const fs::path d = broken_copy(dir, "text", "cameras.txt", cams);
  write_file_atomic(d / "points3D.txt", "");
  write_file_atomic(d / "images.txt", "1 1 0 0 0 nan 0 0 1 a.png\n\n");
  NR_EXPECT_THROW_MSG(read_colmap_model(d), InputError, "images.txt:1");
  write_file_atomic(d / "images.txt", "1 2 0 0 0 0 0 0 1 a.png\n\n");
  NR_EXPECT_THROW_MSG(read_colmap_model(d), InputError, "norm 2");
  write_file_atomic(d / "images.txt", "1 1 0 0 0 0 0 0 1 a.png\n10 20 -1 30\n");
  NR_EXPECT_THROW_MSG(read_colmap_model(d), InputError, "images.txt:2");
  // Names with spaces survive; an empty keypoint line is an image without keypoints.
  write_file_atomic(d / "images.txt", "# header\n1 1 0 0 0 0 0 0 1 my photo.png\n\n2 1 0 0 0 1 0 0 1 b.png\n5 6 -1\n");
  const ColmapModel m = read_colmap_model(d);
  EXPECT_EQ(m.images.at(1).name, "my photo.png");
  EXPECT_TRUE(m.images.at(1).xys.empty());
  EXPECT_EQ(m.images.at(2).point3d_ids, std::vector<int64_t>{-1});
  // A track naming an image or a keypoint that does not exist.
  write_file_atomic(d / "points3D.txt", "7 0 0 1 255 0 0 0.5 3 0\n");
  NR_EXPECT_THROW_MSG(read_colmap_model(d), InputError, "point 7: its track names image 3");
  write_file_atomic(d / "points3D.txt", "7 0 0 1 255 0 0 0.5 2 1\n");
  NR_EXPECT_THROW_MSG(read_colmap_model(d), InputError, "keypoint 1 of image 2, which has 1");
  write_file_atomic(d / "points3D.txt", "7 0 inf 1 255 0 0 0.5 2 0\n");
  NR_EXPECT_THROW_MSG(read_colmap_model(d), InputError, "points3D.txt:1");
  write_file_atomic(d / "points3D.txt", "7 0 0 1 256 0 0 0.5 2 0\n");
  NR_EXPECT_THROW_MSG(read_colmap_model(d), InputError, "outside [0, 255]");
  // A folder without a model; a model without images.
  NR_EXPECT_THROW_MSG(read_colmap_model(dir / "nothing"), InputError, "not a folder");
  fs::create_directories(dir / "empty");
  NR_EXPECT_THROW_MSG(read_colmap_model(dir / "empty"), InputError, "no COLMAP model here");
  fs::remove(d / "images.txt");
  NR_EXPECT_THROW_MSG(read_colmap_model(d), InputError, "images.txt");
}

TEST(ColmapModel, WritersRoundTripInBothFormats) {
  testing::ScratchDir dir;
  const ColmapModel m = read_colmap_model(fixture("binary"));
  write_colmap_model_text(m, dir / "t");
  write_colmap_model_binary(m, dir / "b");
  // Written and read back in each format: the same doubles (text keeps 17 digits).
  const ColmapModel rb = read_colmap_model(dir / "b");
  EXPECT_TRUE(rb.binary);
  ASSERT_EQ(rb.images.size(), m.images.size());
  for (const auto& [id, im] : m.images) {
    EXPECT_TRUE(rb.images.at(id).camera_from_world_rotation.coeffs() == im.camera_from_world_rotation.coeffs());
    EXPECT_TRUE(rb.images.at(id).xys == im.xys);
    EXPECT_TRUE(rb.images.at(id).point3d_ids == im.point3d_ids);
  }
  ASSERT_EQ(rb.points.size(), m.points.size());
  for (const auto& [id, p] : m.points) EXPECT_TRUE(rb.points.at(id).xyz == p.xyz && rb.points.at(id).error == p.error);
  const ColmapModel t = read_colmap_model(dir / "t");
  ASSERT_EQ(t.images.size(), m.images.size());
  for (const auto& [id, im] : m.images) {
    EXPECT_TRUE(t.images.at(id).camera_from_world_translation == im.camera_from_world_translation);
    EXPECT_TRUE(t.images.at(id).xys == im.xys);
  }
  for (const auto& [id, p] : m.points) EXPECT_TRUE(t.points.at(id).xyz == p.xyz);
}

}  // namespace
}  // namespace nrlab::datasets
