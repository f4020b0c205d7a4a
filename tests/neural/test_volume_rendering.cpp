// Volume-rendering compositing: the fused loops against the plain-LibTorch reference (forward
// and backward through every output), against central differences, with early termination,
// and at the extremes (density 0 and 1e10, rays with no samples, zero-length segments): outputs
// and gradients stay finite and take their limiting values.
#include <random>

#include "core/base/error.h"
#include "neural/render/volume_rendering.h"
#include "tests/neural/gradcheck.h"
#include "tests/testing/testing.h"

namespace nrlab::neural {
namespace {

/// Packed samples of `counts.size()` rays: densities spanning empty to opaque, colours in
/// [0, 1], increasing t with positive dt.
struct Samples {
  torch::Tensor sigma, rgb, t, dt, rays, background;
};

Samples make_samples(const std::vector<int64_t>& counts, torch::Dtype dtype, uint64_t seed) {
  torch::manual_seed(seed);
  int64_t n = 0;
  std::vector<int64_t> rays;
  for (int64_t c : counts) {
    rays.push_back(n);
    rays.push_back(c);
    n += c;
  }
  Samples s;
  auto o = torch::TensorOptions().dtype(dtype);
  s.sigma = torch::rand({n}, o) * 4;  // tau per sample up to ~0.4: rays stay partly transparent
  s.rgb = torch::rand({n, 3}, o);
  s.dt = torch::rand({n}, o) * 0.1 + 0.01;
  s.t = torch::zeros({n}, o);
  for (size_t r = 0, i = 0; r < counts.size(); ++r) {
    double t = 0.5;
    for (int64_t k = 0; k < counts[r]; ++k, ++i) {
      t += s.dt[static_cast<int64_t>(i)].item<double>();
      s.t[static_cast<int64_t>(i)] = t;
    }
  }
  s.rays = torch::tensor(rays, torch::kInt64).view({-1, 2});
  s.background = torch::rand({static_cast<int64_t>(counts.size()), 3}, o);
  return s;
}

const std::vector<int64_t> kCounts = {0, 1, 2, 7, 16, 33, 64, 5};

/// sum(color * a) + sum(opacity * b) + sum(depth * c) for fixed random weights.
torch::Tensor weighted(const CompositeResult& r, uint64_t seed) {
  torch::manual_seed(seed);
  auto o = r.color.options();
  torch::Tensor a = torch::randn(r.color.sizes(), o), b = torch::randn(r.opacity.sizes(), o),
                c = torch::randn(r.depth.sizes(), o);
  return (r.color * a).sum() + (r.opacity * b).sum() + (r.depth * c).sum();
}

TEST(Composite, MatchesTheLibTorchReferenceForwardAndBackward) {
  for (auto dtype : {torch::kFloat64, torch::kFloat32}) {
    const double tol = dtype == torch::kFloat64 ? 1e-12 : 2e-5;
    Samples s = make_samples(kCounts, dtype, 1);
    torch::Tensor sigma_a = s.sigma.clone().requires_grad_(true), rgb_a = s.rgb.clone().requires_grad_(true);
    torch::Tensor sigma_b = s.sigma.clone().requires_grad_(true), rgb_b = s.rgb.clone().requires_grad_(true);
    CompositeResult fused = composite(sigma_a, rgb_a, s.t, s.dt, s.rays, s.background, {0.0});
    CompositeResult ref = composite_reference(sigma_b, rgb_b, s.t, s.dt, s.rays, s.background);
    EXPECT_TRUE(torch::allclose(fused.color, ref.color, tol, tol));
    EXPECT_TRUE(torch::allclose(fused.opacity, ref.opacity, tol, tol));
    EXPECT_TRUE(torch::allclose(fused.depth, ref.depth, tol, tol));
    EXPECT_TRUE(torch::equal(fused.samples_used, ref.samples_used));
    // An empty ray shows the background.
    EXPECT_TRUE(torch::allclose(fused.color[0], s.background[0]));
    EXPECT_EQ(fused.opacity[0].item<double>(), 0.0);
    weighted(fused, 7).backward();
    weighted(ref, 7).backward();
    EXPECT_TRUE(torch::allclose(sigma_a.grad(), sigma_b.grad(), tol * 10, tol * 10))
        << (sigma_a.grad() - sigma_b.grad()).abs().max();
    EXPECT_TRUE(torch::allclose(rgb_a.grad(), rgb_b.grad(), tol, tol));
  }
}

TEST(Composite, GradientsMatchCentralDifferences) {
  Samples s = make_samples({3, 9, 1}, torch::kFloat64, 2);
  auto through_sigma = [&](const torch::Tensor& sigma) {
    CompositeResult r = composite(sigma, s.rgb, s.t, s.dt, s.rays, s.background, {0.0});
    return torch::cat({r.color.view({-1}), r.opacity, r.depth});
  };
  auto through_rgb = [&](const torch::Tensor& rgb) {
    CompositeResult r = composite(s.sigma, rgb, s.t, s.dt, s.rays, s.background, {0.0});
    return torch::cat({r.color.view({-1}), r.opacity, r.depth});
  };
  torch::manual_seed(3);
  torch::Tensor w = torch::randn({3 * 3 + 3 + 3}, torch::kFloat64);
  testing::expect_gradients_match(testing::autograd_gradient(through_sigma, s.sigma, w),
                                  testing::numeric_gradient(through_sigma, s.sigma, w, 1e-6), 1e-6,
                                  1e-8, "d/dsigma");
  testing::expect_gradients_match(testing::autograd_gradient(through_rgb, s.rgb, w),
                                  testing::numeric_gradient(through_rgb, s.rgb, w, 1e-6), 1e-6, 1e-8,
                                  "d/drgb");
}

TEST(Composite, EarlyTerminationStopsOpaqueRaysWithinTheThreshold) {
  Samples s = make_samples({200, 200, 3}, torch::kFloat64, 4);
  s.sigma *= 5;  // opaque long before the end
  torch::Tensor sigma = s.sigma.clone().requires_grad_(true);
  CompositeResult early = composite(sigma, s.rgb, s.t, s.dt, s.rays, s.background, {1e-4});
  CompositeResult full = composite_reference(s.sigma, s.rgb, s.t, s.dt, s.rays, s.background);
  auto used = early.samples_used.accessor<int64_t, 1>();
  EXPECT_LT(used[0], 200);
  EXPECT_LT(used[1], 200);
  EXPECT_EQ(used[2], 3) << "a ray that stays transparent uses every sample";
  // What the skipped samples could still add is bounded by the transmittance left (< 1e-4).
  EXPECT_LT((early.color - full.color).abs().max().item<double>(), 1e-4);
  EXPECT_LT((early.opacity - full.opacity).abs().max().item<double>(), 1e-4);
  EXPECT_GE(early.opacity[0].item<double>(), 1 - 1e-4);
  early.color.sum().backward();
  torch::Tensor g = sigma.grad();
  EXPECT_EQ(g.narrow(0, used[0], 200 - used[0]).abs().max().item<double>(), 0.0)
      << "no gradient behind the termination point";
}

TEST(Composite, ExtremesStayFinite) {
  for (auto dtype : {torch::kFloat32, torch::kFloat64}) {
    SCOPED_TRACE(c10::toString(dtype));
    // Ray 0: density 0 everywhere; ray 1: density 1e10; ray 2: no samples; ray 3: zero-length
    // segments with huge density.
    auto o = torch::TensorOptions().dtype(dtype);
    torch::Tensor sigma = torch::tensor({0.0, 0.0, 0.0, 1e10, 1e10, 1e10, 1e10, 1e10}, o);
    torch::Tensor dt = torch::tensor({0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.0, 0.0}, o);
    torch::Tensor t = torch::arange(8, o);
    torch::Tensor rgb = torch::rand({8, 3}, o);
    torch::Tensor rays = torch::tensor({0, 3, 3, 3, 6, 0, 6, 2}, torch::kInt64).view({-1, 2});
    torch::Tensor bg = torch::tensor({0.2, 0.4, 0.6}, o);
    for (double threshold : {0.0, 1e-4}) {
      torch::Tensor sg = sigma.clone().requires_grad_(true), cg = rgb.clone().requires_grad_(true);
      CompositeResult r = composite(sg, cg, t, dt, rays, bg, {threshold});
      EXPECT_TRUE(torch::isfinite(r.color).all().item<bool>());
      EXPECT_TRUE(torch::allclose(r.color[0], bg)) << "empty space shows the background";
      EXPECT_TRUE(torch::allclose(r.color[1], rgb[3])) << "an opaque first sample is all you see";
      EXPECT_EQ(r.opacity[1].item<double>(), 1.0);
      EXPECT_TRUE(torch::allclose(r.color[2], bg)) << "a ray that misses the box";
      EXPECT_TRUE(torch::allclose(r.color[3], bg)) << "zero-length segments add nothing";
      weighted(r, 5).backward();
      EXPECT_TRUE(torch::isfinite(sg.grad()).all().item<bool>());
      EXPECT_TRUE(torch::isfinite(cg.grad()).all().item<bool>());
      EXPECT_EQ(cg.grad()[4].abs().max().item<double>(), 0.0) << "hidden behind an opaque sample";
    }
  }
}

TEST(Composite, BadInputIsAnError) {
  Samples s = make_samples({2, 3}, torch::kFloat32, 6);
  torch::Tensor bad_rays = torch::tensor({0, 2, 2, 9}, torch::kInt64).view({-1, 2});
  NR_EXPECT_THROW_MSG(composite(s.sigma, s.rgb, s.t, s.dt, bad_rays, s.background), InternalError,
                      "outside the 5 samples");
  NR_EXPECT_THROW_MSG(composite(s.sigma, s.rgb.narrow(1, 0, 2), s.t, s.dt, s.rays, s.background),
                      InternalError, "rgb");
}

}  // namespace
}  // namespace nrlab::neural
