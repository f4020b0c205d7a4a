#include "core/base/error.h"
#include "datasets/views/camera_paths.h"
#include "tests/testing/testing.h"

namespace nrlab {
namespace {

TEST(CameraPaths, CamerasLookAtTheTargetFromTheRadius) {
  for (const char* kind : {"sphere", "hemisphere", "spiral"}) {
    datasets::CameraPath path;
    path.kind = datasets::CameraPath::parse_kind(kind);
    path.target = {0.5f, 0, -1};
    path.radius = 3;
    auto poses = path.poses(50);
    ASSERT_EQ(poses.size(), 50u);
    double mean_up = 0;
    for (const auto& p : poses) {
      Vec3f eye = p.point({0, 0, 0});
      EXPECT_NEAR(distance(eye, path.target), 3.f, 1e-4f);
      Vec3f forward = normalize(p.vector({0, 0, -1}));
      Vec3f to_target = normalize(path.target - eye);
      EXPECT_NEAR(dot(forward, to_target), 1.f, 1e-5f) << kind;
      mean_up += (eye - path.target).y;
      if (std::string(kind) != "sphere") {
        EXPECT_GT((eye - path.target).y, 0.f) << kind;
      }
    }
    // The sphere is balanced; the hemisphere and spiral stay above the equator.
    if (std::string(kind) == "sphere") {
      EXPECT_NEAR(mean_up / 50, 0.0, 0.05);
    }
  }
  datasets::CameraPath bad;
  EXPECT_THROW(bad.poses(0), InputError);
  EXPECT_THROW(datasets::CameraPath::parse_kind("cube"), InputError);
}

TEST(CameraPaths, FibonacciCoverageIsEven) {
  // The largest angular gap between a random direction and its nearest camera shrinks like
  // 1/sqrt(n): with 200 cameras on the sphere every direction is within ~15 degrees.
  datasets::CameraPath path;
  path.kind = datasets::CameraPath::Kind::Sphere;
  auto poses = path.poses(200);
  float worst = 0;
  for (int i = 0; i < 2000; ++i) {
    float z = -1 + 2 * (static_cast<float>(i) + 0.5f) / 2000.f,
          phi = 2.399963f * static_cast<float>(i);
    Vec3f d(std::sqrt(1 - z * z) * std::cos(phi), z, std::sqrt(1 - z * z) * std::sin(phi));
    float best = -1;
    for (const auto& p : poses) best = std::max(best, dot(d, normalize(p.point({0, 0, 0}))));
    worst = std::max(worst, std::acos(std::min(1.f, best)));
  }
  EXPECT_LT(degrees(worst), 15.f);
}

}  // namespace
}  // namespace nrlab
