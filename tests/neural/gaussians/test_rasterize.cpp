// The fused splatting rasterizer against the plain-LibTorch reference (forward, and backward
// for every parameter and the 2D-mean probe), against central differences in float64, for 1
// and 2 threads (the same bits), and on the hard cases: Gaussians behind the camera, straddling
// the near plane, far outside the frustum, with zero and huge scales, a near-zero quaternion,
// saturated and zero opacity, equal depths, footprints across tile borders.
#include <cmath>

#include "core/base/parallel.h"
#include "neural/gaussians/rasterize.h"
#include "tests/neural/gradcheck.h"
#include "tests/testing/testing.h"

namespace nrlab::neural {
namespace {

struct Scene {
  torch::Tensor means, log_scales, quats, opacity_logits, colors, background;
  SplatCamera camera;
};

/// A camera at the origin looking down +z (OpenCV axes), 40x36 pixels: 3x3 tiles, the last
/// row and column partial.
SplatCamera test_camera() {
  SplatCamera c;
  c.width = 40;
  c.height = 36;
  c.fx = 34;
  c.fy = 31;
  c.cx = 19.5;
  c.cy = 18.25;
  return c;
}

/// N random Gaussians 2.5-5.5 in front of the camera, most of them inside the view.
Scene random_scene(int64_t n, torch::Dtype dtype, uint64_t seed) {
  torch::manual_seed(seed);
  auto o = torch::TensorOptions().dtype(dtype);
  Scene s;
  s.camera = test_camera();
  torch::Tensor z = torch::rand({n, 1}, o) * 3 + 2.5;
  torch::Tensor xy = (torch::rand({n, 2}, o) * 1.4 - 0.7) * z;
  s.means = torch::cat({xy, z}, 1);
  s.log_scales = torch::log(torch::rand({n, 3}, o) * 0.25 + 0.05);
  s.quats = torch::randn({n, 4}, o);
  s.opacity_logits = torch::randn({n}, o) * 1.5;
  s.colors = torch::rand({n, 3}, o);
  s.background = torch::tensor({0.2, 0.5, 0.9}, o);
  return s;
}

/// rasterize() or rasterize_reference() of a scene, with the probe.
using RasterFn = SplatOutput (*)(const torch::Tensor&, const torch::Tensor&, const torch::Tensor&,
                                 const torch::Tensor&, const torch::Tensor&, const torch::Tensor&,
                                 const SplatCamera&, const RasterOptions&, const torch::Tensor&);

/// The gradients of sum(image * weights) for every input (means, log_scales, quats,
/// opacity_logits, colors, probe), and the output.
struct Gradients {
  SplatOutput out;
  std::vector<torch::Tensor> grads;
};
Gradients gradients(RasterFn fn, const Scene& s, const torch::Tensor& weights,
                    const RasterOptions& options = {}) {
  std::vector<torch::Tensor> in = {s.means, s.log_scales, s.quats, s.opacity_logits, s.colors,
                                   torch::zeros({s.means.size(0), 2}, s.means.options())};
  for (auto& t : in) t = t.detach().clone().requires_grad_(true);
  Gradients g;
  g.out = fn(in[0], in[1], in[2], in[3], in[4], s.background, s.camera, options, in[5]);
  (g.out.image * weights).sum().backward();
  for (auto& t : in) g.grads.push_back(t.grad().defined() ? t.grad().detach() : torch::zeros_like(t));
  return g;
}

const char* kNames[] = {"means", "log_scales", "quats", "opacity_logits", "colors", "mean2d"};

void expect_all_finite(const Gradients& g, const std::string& what) {
  EXPECT_TRUE(torch::isfinite(g.out.image).all().item<bool>()) << what << ": image";
  EXPECT_TRUE(torch::isfinite(g.out.alpha).all().item<bool>()) << what << ": alpha";
  for (size_t k = 0; k < g.grads.size(); ++k)
    EXPECT_TRUE(torch::isfinite(g.grads[k]).all().item<bool>()) << what << ": d " << kNames[k];
}

/// Fused and reference agree on image, alpha, radii and every gradient.
void expect_matches_reference(const Scene& s, double rtol, double atol, const std::string& what,
                              const RasterOptions& options = {}) {
  torch::manual_seed(99);
  const torch::Tensor w = torch::rand({s.camera.height, s.camera.width, 3}, s.means.options()) - 0.3;
  const Gradients fused = gradients(&rasterize, s, w, options);
  const Gradients ref = gradients(&rasterize_reference, s, w, options);
  expect_all_finite(fused, what + " fused");
  expect_all_finite(ref, what + " reference");
  EXPECT_TRUE(torch::equal(fused.out.radii, ref.out.radii)) << what;
  EXPECT_EQ(fused.out.tile_entries, ref.out.tile_entries) << what;
  EXPECT_TRUE(torch::allclose(fused.out.image, ref.out.image, rtol, atol))
      << what << ": image differs by " << (fused.out.image - ref.out.image).abs().max().item<double>();
  EXPECT_TRUE(torch::allclose(fused.out.alpha, ref.out.alpha, rtol, atol)) << what << ": alpha";
  for (size_t k = 0; k < fused.grads.size(); ++k) {
    const double scale = ref.grads[k].abs().max().item<double>();
    EXPECT_TRUE(torch::allclose(fused.grads[k], ref.grads[k], rtol, atol * std::max(1.0, scale)))
        << what << ": d " << kNames[k] << " differs by "
        << (fused.grads[k] - ref.grads[k]).abs().max().item<double>() << " (largest " << scale << ")";
  }
}

TEST(SplatRasterizer, MatchesTheReferenceInFloat64) {
  for (uint64_t seed : {1, 2, 3}) {
    expect_matches_reference(random_scene(40, torch::kFloat64, seed), 1e-9, 1e-10,
                             "seed " + std::to_string(seed));
  }
}

TEST(SplatRasterizer, Float32MatchesTheFloat64Reference) {
  const Scene s64 = random_scene(40, torch::kFloat64, 4);
  Scene s32 = s64;
  for (torch::Tensor* t : {&s32.means, &s32.log_scales, &s32.quats, &s32.opacity_logits, &s32.colors,
                           &s32.background})
    *t = t->to(torch::kFloat32);
  const SplatOutput a = rasterize(s32.means, s32.log_scales, s32.quats, s32.opacity_logits,
                                  s32.colors, s32.background, s32.camera);
  const SplatOutput b = rasterize_reference(s64.means, s64.log_scales, s64.quats, s64.opacity_logits,
                                            s64.colors, s64.background, s64.camera);
  // float32 rounding of alpha can move a pixel across the 1/255 skip; elsewhere ~1e-6.
  const torch::Tensor diff = (a.image.to(torch::kFloat64) - b.image).abs();
  EXPECT_LT(diff.mean().item<double>(), 1e-5);
  EXPECT_LT(diff.max().item<double>(), 2e-2);
}

TEST(SplatRasterizer, GradientsMatchCentralDifferences) {
  // Without the skip and stop thresholds the image is smooth in every parameter (up to the
  // integer tile ranges, which a 1e-6 step does not cross here), so central differences apply.
  RasterOptions smooth;
  smooth.alpha_min = 0;
  smooth.min_transmittance = 0;
  smooth.alpha_max = 0.9999;  // no Gaussian of this scene reaches it
  const Scene s = random_scene(6, torch::kFloat64, 7);
  torch::manual_seed(5);
  const torch::Tensor w = torch::rand({s.camera.height, s.camera.width, 3}, torch::kFloat64);
  const Gradients g = gradients(&rasterize, s, w, smooth);
  const std::vector<torch::Tensor> inputs = {s.means, s.log_scales, s.quats, s.opacity_logits, s.colors};
  for (size_t k = 0; k < inputs.size(); ++k) {
    auto f = [&](const torch::Tensor& x) {
      std::vector<torch::Tensor> in = inputs;
      in[k] = x;
      return rasterize(in[0], in[1], in[2], in[3], in[4], s.background, s.camera, smooth).image;
    };
    const torch::Tensor numeric = testing::numeric_gradient(f, inputs[k], w, 1e-6);
    testing::expect_gradients_match(g.grads[k], numeric, 1e-5, 1e-7, kNames[k]);
  }
  // The probe: a shift of every 2D mean, in pixels. Its effect per unit is ~100x smaller than
  // a world-space unit's, so a 1e-6 step would leave mostly float64 rounding noise (seen:
  // 7e-4 relative); at 1e-4 the quotient agrees with the analytic value to 1e-8.
  auto f = [&](const torch::Tensor& probe) {
    return rasterize(s.means, s.log_scales, s.quats, s.opacity_logits, s.colors, s.background,
                     s.camera, smooth, probe).image;
  };
  const torch::Tensor numeric = testing::numeric_gradient(f, torch::zeros({6, 2}, torch::kFloat64), w, 1e-4);
  testing::expect_gradients_match(g.grads[5], numeric, 1e-5, 1e-7, "mean2d");
}

TEST(SplatRasterizer, TheSameBitsForOneAndTwoThreads) {
  const Scene s = random_scene(300, torch::kFloat32, 11);
  torch::manual_seed(3);
  const torch::Tensor w = torch::rand({s.camera.height, s.camera.width, 3});
  const int before = num_threads();
  set_num_threads(1);
  const Gradients one = gradients(&rasterize, s, w);
  set_num_threads(2);
  for (int run = 0; run < 5; ++run) {
    const Gradients two = gradients(&rasterize, s, w);
    EXPECT_TRUE(torch::equal(one.out.image, two.out.image));
    for (size_t k = 0; k < one.grads.size(); ++k)
      EXPECT_TRUE(torch::equal(one.grads[k], two.grads[k])) << kNames[k];
  }
  set_num_threads(before);
}

/// A scene of the hard cases, one Gaussian each, over a few ordinary ones.
Scene hard_cases(torch::Dtype dtype) {
  Scene s = random_scene(12, dtype, 21);
  auto set_row = [](torch::Tensor& t, int64_t row, std::vector<double> v) {
    t[row] = torch::tensor(v, t.options());
  };
  set_row(s.means, 0, {0.1, 0.1, -2.0});        // behind the camera
  set_row(s.means, 1, {0.0, 0.2, 0.005});       // centre in front of the near plane
  set_row(s.log_scales, 1, {0.0, 0.0, 0.0});    // ... and straddling it
  set_row(s.means, 2, {30.0, 0.0, 2.0});        // far outside the frustum (Jacobian clamp)
  set_row(s.log_scales, 2, {1.5, 1.5, 1.5});
  set_row(s.log_scales, 3, {-30.0, -30.0, -30.0});  // zero scale: the low-pass alone
  set_row(s.log_scales, 4, {10.0, 10.0, 10.0});     // huge scale
  set_row(s.quats, 5, {1e-20, 2e-20, 0.0, 1e-20});  // near-zero quaternion
  s.opacity_logits[6] = 30.0;                       // saturated: alpha clamped at 0.99
  s.opacity_logits[7] = -30.0;                      // transparent
  set_row(s.means, 8, {0.3, -0.2, 3.0});            // equal depth, overlapping
  set_row(s.means, 9, {0.32, -0.21, 3.0});
  set_row(s.means, 10, {(16.0 - 19.5) / 34 * 4, 0.0, 4.0});  // on a tile border
  set_row(s.log_scales, 11, {-0.5, -9.0, -0.5});    // flat: a near-degenerate covariance
  return s;
}

TEST(SplatRasterizer, HardCasesStayFiniteAndMatchTheReference) {
  expect_matches_reference(hard_cases(torch::kFloat64), 1e-9, 1e-10, "hard cases");
  Scene s = hard_cases(torch::kFloat32);
  torch::manual_seed(2);
  const Gradients g = gradients(&rasterize, s, torch::rand({s.camera.height, s.camera.width, 3}));
  expect_all_finite(g, "float32 hard cases");
  // Culled: behind the camera and in front of the near plane; their gradients are zero.
  EXPECT_EQ(g.out.radii[0].item<int>(), 0);
  EXPECT_EQ(g.out.radii[1].item<int>(), 0);
  for (size_t k = 0; k < 5; ++k) {
    EXPECT_EQ(g.grads[k][0].abs().sum().item<double>(), 0) << kNames[k];
    EXPECT_EQ(g.grads[k][1].abs().sum().item<double>(), 0) << kNames[k];
  }
  EXPECT_GT(g.out.radii[3].item<int>(), 0);  // a zero-scale Gaussian is still a low-pass blob
}

TEST(SplatRasterizer, OpaqueStacksStopAtTheTransmittanceFloor) {
  // 64 saturated Gaussians over the image: every pixel stops; the background never shows.
  Scene s = random_scene(64, torch::kFloat64, 5);
  s.opacity_logits.fill_(20.0);
  s.log_scales.fill_(std::log(2.0));
  const SplatOutput a = rasterize(s.means, s.log_scales, s.quats, s.opacity_logits, s.colors,
                                  s.background, s.camera);
  EXPECT_GT(a.alpha.min().item<double>(), 1 - 1e-4 / 0.01);
  expect_matches_reference(s, 1e-9, 1e-10, "opaque stack");
}

TEST(SplatRasterizer, NoGaussiansShowTheBackground) {
  Scene s = random_scene(0, torch::kFloat32, 1);
  const SplatOutput a = rasterize(s.means, s.log_scales, s.quats, s.opacity_logits, s.colors,
                                  s.background, s.camera);
  EXPECT_TRUE(torch::allclose(a.image, s.background.expand({36, 40, 3})));
  EXPECT_EQ(a.alpha.abs().max().item<float>(), 0.f);
}

}  // namespace
}  // namespace nrlab::neural
