// Camera models and the OpenGL / OpenCV / COLMAP conventions.
#include <random>

#include "core/camera/camera.h"
#include "core/camera/filter.h"
#include "core/config/config.h"
#include "tests/testing/testing.h"

namespace nrlab {
namespace {

using testing::expect_near;

TEST(Camera, CentreRayAndFieldOfView) {
  CameraDesc d;
  d.world_from_camera = Transform::look_at({0, 0, 5}, {0, 0, 0}, {0, 1, 0});
  d.fov_y_deg = 60;
  Camera cam(d, {200, 100});
  Ray centre = cam.generate_ray({100, 50});
  expect_near(centre.o, Vec3f(0, 0, 5), 1e-6f);
  expect_near(centre.d, Vec3f(0, 0, -1), 1e-6f);
  // The top edge of the film is at half the vertical field of view, pointing up (+y).
  Ray top = cam.generate_ray({100, 0});
  EXPECT_NEAR(degrees(std::acos(dot(top.d, centre.d))), 30.f, 1e-3f);
  EXPECT_GT(top.d.y, 0);
  Ray right = cam.generate_ray({200, 50});
  EXPECT_GT(right.d.x, 0);
  EXPECT_NEAR(cam.intrinsics().fov_y_deg(), 60.f, 1e-3f);
  EXPECT_NEAR(cam.intrinsics().fov_x_deg(), degrees(2 * std::atan(2 * std::tan(radians(30)))),
              1e-3f);
}

TEST(Camera, ProjectInvertsGenerateRay) {
  CameraDesc d;
  d.world_from_camera = Transform::look_at({1, 2, 3}, {0, 0.5f, 0}, {0, 1, 0});
  d.fov_y_deg = 45;
  for (auto proj : {CameraDesc::Projection::Perspective, CameraDesc::Projection::Orthographic}) {
    d.projection = proj;
    Camera cam(d, {64, 48});
    std::mt19937 rng(5);
    std::uniform_real_distribution<float> u(0, 1);
    for (int i = 0; i < 1000; ++i) {
      Vec2f p(u(rng) * 64, u(rng) * 48);
      Ray r = cam.generate_ray(p);
      auto back = cam.project(r.at(2.5f));
      ASSERT_TRUE(back);
      EXPECT_NEAR(back->x, p.x, 2e-3f);
      EXPECT_NEAR(back->y, p.y, 2e-3f);
    }
    EXPECT_FALSE(proj == CameraDesc::Projection::Perspective && cam.project(Vec3f(2, 3.5f, 6)));
  }
}

TEST(Camera, OpenCVIntrinsicsAgreeWithRays) {
  // A point in OpenCV camera space projects with the pinhole formula to the pixel whose ray
  // passes through it.
  Intrinsics k{500, 520, 330, 250, 640, 480};
  Transform world_from_gl = Transform::look_at({0.5f, -1, 2}, {0, 0, 0}, {0, 0, 1});
  Camera cam(k, world_from_gl);
  Transform cv_from_world = world_from_cv_camera(world_from_gl).inverse();
  Vec3f p_world(0.1f, 0.2f, -0.3f);
  Vec3f p_cv = cv_from_world.point(p_world);
  ASSERT_GT(p_cv.z, 0);  // in front of the camera in OpenCV axes
  Vec2f pix(k.fx * p_cv.x / p_cv.z + k.cx, k.fy * p_cv.y / p_cv.z + k.cy);
  auto projected = cam.project(p_world);
  ASSERT_TRUE(projected);
  EXPECT_NEAR(projected->x, pix.x, 1e-3f);
  EXPECT_NEAR(projected->y, pix.y, 1e-3f);
  Ray r = cam.generate_ray(pix);
  expect_near(r.d, normalize(p_world - r.o), 1e-5f);
}

TEST(Camera, ConventionConversionsRoundTrip) {
  std::mt19937 rng(9);
  std::normal_distribution<float> g;
  for (int i = 0; i < 200; ++i) {
    Vec3f eye(g(rng), g(rng), g(rng)), target(g(rng), g(rng), g(rng));
    Transform gl = Transform::look_at(eye, target, {0, 1, 0});
    Transform cv = world_from_cv_camera(gl);
    // OpenCV looks down +z and has y down; OpenGL looks down -z with y up.
    expect_near(cv.vector({0, 0, 1}), gl.vector({0, 0, -1}), 1e-5f);
    expect_near(cv.vector({0, 1, 0}), gl.vector({0, -1, 0}), 1e-5f);
    Transform back = world_from_gl_camera(cv);
    for (int r = 0; r < 4; ++r)
      for (int c = 0; c < 4; ++c) EXPECT_NEAR(back.matrix().m[r][c], gl.matrix().m[r][c], 1e-5f);
    // COLMAP (q, t) round trip.
    Vec4f q;
    Vec3f t;
    colmap_from_world_from_camera(gl, &q, &t);
    EXPECT_GE(q.x, 0.f);
    EXPECT_NEAR(q.x * q.x + q.y * q.y + q.z * q.z + q.w * q.w, 1.f, 1e-5f);
    Transform from_colmap = world_from_camera_from_colmap(q, t);
    for (int r = 0; r < 4; ++r)
      for (int c = 0; c < 4; ++c)
        EXPECT_NEAR(from_colmap.matrix().m[r][c], gl.matrix().m[r][c], 1e-4f);
    // COLMAP's camera centre is -R^T t.
    expect_near(from_colmap.point({0, 0, 0}), eye, 1e-4f);
  }
  // Identity COLMAP pose: camera at the origin looking down +z (OpenCV), so GL -z maps to +z.
  Transform id = world_from_camera_from_colmap({1, 0, 0, 0}, {0, 0, 0});
  expect_near(id.vector({0, 0, -1}), Vec3f(0, 0, 1), 1e-6f);
  expect_near(id.vector({0, 1, 0}), Vec3f(0, -1, 0), 1e-6f);
}

TEST(PixelFilter, SamplesFollowTheFilter) {
  for (const char* type : {"box", "tent", "gaussian"}) {
    Config c = Config::parse(std::string("filter: ") + type, "f.yaml", "");
    PixelFilter f = PixelFilter::from_config(c);
    // Histogram of x offsets against the 1D marginal (the filters are separable).
    const int kBins = 20, kN = 200000;
    std::vector<int> hist(kBins, 0);
    std::mt19937 rng(2);
    std::uniform_real_distribution<float> u(0, 1);
    for (int i = 0; i < kN; ++i) {
      Vec2f o = f.sample({u(rng), u(rng)});
      ASSERT_LE(std::fabs(o.x), f.radius() + 1e-5f);
      int b = std::min(kBins - 1, static_cast<int>((o.x + f.radius()) / (2 * f.radius()) * kBins));
      hist[static_cast<size_t>(b)]++;
    }
    for (int b = 0; b < kBins; ++b) {
      // Expected mass of the bin: integrate the 1D pdf (pdf(x, 0) / pdf(0, 0) * pdf_y(0)...)
      // numerically via the separable 2D pdf with y fixed at 0.
      double mass = 0;
      const int kSub = 100;
      for (int s = 0; s < kSub; ++s) {
        float x = -f.radius() + (static_cast<float>(b) + (static_cast<float>(s) + 0.5f) / kSub) * 2 *
                                  f.radius() / kBins;
        mass += f.pdf({x, 0}) / f.pdf({0, 0}) * (2 * f.radius() / kBins / kSub);
      }
      // Normalize by the 1D integral of pdf(x,0)/pdf(0,0).
      double total = 0;
      for (int s = 0; s < 10000; ++s) {
        float x = -f.radius() + (static_cast<float>(s) + 0.5f) * 2 * f.radius() / 10000;
        total += f.pdf({x, 0}) / f.pdf({0, 0}) * (2 * f.radius() / 10000);
      }
      double expected = mass / total * kN;
      // 5 sigma of a binomial count: a false failure here has probability ~1e-5 over all bins.
      EXPECT_NEAR(hist[static_cast<size_t>(b)], expected, 5 * std::sqrt(expected) + 1)
          << type << " bin " << b;
    }
  }
  Config bad = Config::parse("filter: tent\nfilter_radius: -1\n", "f.yaml", "");
  NR_EXPECT_THROW_MSG(PixelFilter::from_config(bad), ConfigError, "filter_radius");
}

}  // namespace
}  // namespace nrlab
