// Tests for core/image/metrics: MSE, relMSE, PSNR and SSIM against values computed
// independently with numpy, identities (SSIM(a, a) = 1, PSNR(a, a) = inf, symmetry), a constant
// offset case computed on paper, error images and the error cases.
// nrlab-test-labels: unit
#include <cmath>
#include <limits>

#include "core/base/error.h"
#include "core/image/metrics.h"
#include "core/image/tonemap.h"
#include "tests/testing/testing.h"

namespace nrlab {
namespace {

// The expected values below were computed once with this independent numpy implementation
// (python3 with Debian's python3-numpy 1.24; run it with /usr/bin/python3). It evaluates SSIM
// the way Wang's ssim_index.m does: a 2-D 11x11 Gaussian window (sigma 1.5) normalized to sum
// 1, applied at every position fully inside the image, explicitly per window (no separable
// filtering, unlike the C++ code), then averaged over windows and channels. The images are
// built in float32 with the same formulas as make_case() below, so both sides see identical
// inputs.
// clang-format off
/*
import numpy as np
f32 = np.float32

def img(w, h, c, fn):
    a = np.zeros((h, w, c), dtype=np.float32)
    for y in range(h):
        for x in range(w):
            for k in range(c):
                a[y, x, k] = fn(x, y, k)
    return a

# Test images: the same formulas as make_case_*() in test_metrics.cpp, in float32.
A1 = img(11, 11, 1, lambda x, y, c: f32((x * 7 + y * 3) % 11) / f32(10))
B1 = img(11, 11, 1, lambda x, y, c: f32((x * 5 + y * 2 + 3) % 13) / f32(12))
A2 = img(12, 13, 3, lambda x, y, c: f32((x * x + 3 * y + 5 * c) % 17) / f32(16))
B2 = img(12, 13, 3, lambda x, y, c: f32((x * x + 3 * y + 5 * c) % 17) / f32(16) + f32((x + 2 * y + c) % 5 - 2) / f32(64))
A3 = img(16, 16, 3, lambda x, y, c: f32((x + 16 * y + 37 * c) % 256) / f32(255))
B3 = img(16, 16, 3, lambda x, y, c: f32((x * 3 + y * 5 + c * 7) % 256) / f32(255))

def mse(a, b):
    return np.mean((a.astype(np.float64) - b.astype(np.float64)) ** 2)

def relmse(a, b, eps=1e-2):
    a = a.astype(np.float64); b = b.astype(np.float64)
    return np.mean((a - b) ** 2 / (b * b + eps))

def psnr(a, b, peak=1.0):
    return 10 * np.log10(peak * peak / mse(a, b))

def ssim(a, b, L=1.0, K1=0.01, K2=0.03, n=11, sigma=1.5):
    # Wang et al. 2004 / ssim_index.m: window = fspecial('gaussian', 11, 1.5) normalized,
    # every window fully inside the image ('valid'), mean over windows and channels.
    r = np.arange(n) - (n - 1) / 2
    w = np.exp(-(r[:, None] ** 2 + r[None, :] ** 2) / (2 * sigma * sigma))
    w /= w.sum()
    C1 = (K1 * L) ** 2; C2 = (K2 * L) ** 2
    a = a.astype(np.float64); b = b.astype(np.float64)
    h, wd, ch = a.shape
    vals = []
    for c in range(ch):
        for y in range(h - n + 1):
            for x in range(wd - n + 1):
                pa = a[y:y + n, x:x + n, c]; pb = b[y:y + n, x:x + n, c]
                ma = (w * pa).sum(); mb = (w * pb).sum()
                va = (w * pa * pa).sum() - ma * ma
                vb = (w * pb * pb).sum() - mb * mb
                cov = (w * pa * pb).sum() - ma * mb
                vals.append(((2 * ma * mb + C1) * (2 * cov + C2)) /
                            ((ma * ma + mb * mb + C1) * (va + vb + C2)))
    return np.mean(vals)

def srgb(v):
    v = np.clip(v.astype(np.float64), 0, 1)
    return np.where(v <= 0.0031308, 12.92 * v, 1.055 * v ** (1 / 2.4) - 0.055)

for name, a, b in [("1", A1, B1), ("2", A2, B2), ("3", A3, B3)]:
    print(f"case {name}: mse {mse(a, b):.17g} psnr {psnr(a, b):.17g} ssim {ssim(a, b):.17g} "
          f"relmse {relmse(a, b):.17g}")
print(f"case 3 hdr (x4): mse {mse(4 * A3, 4 * B3):.17g} relmse {relmse(4 * A3, 4 * B3):.17g} psnr_peak4 {psnr(4 * A3, 4 * B3, 4.0):.17g}")
print(f"case 2 srgb: psnr {psnr(srgb(A2), srgb(B2)):.17g} ssim {ssim(srgb(A2), srgb(B2)):.17g}")
print(f"case 2 ssim L=2: {ssim(A2, B2, L=2.0):.17g}")
*/
// Its output:
//   case 1: mse 0.16528925527882671 psnr 7.8175537706849187 ssim -0.064647404621332588 relmse 3.1343435014700196
//   case 2: mse 0.00048775958199786325 psnr 33.117941901693804 ssim 0.9974098472968973 relmse 0.007700110260189923
//   case 3: mse 0.13378188129652582 psnr 8.736027011105854 ssim 0.33445907298822453 relmse 1.650378382182377
//   case 3 hdr (x4): mse 2.1405101007444132 relmse 2.1114101767870186 psnr_peak4 8.736027011105854
//   case 2 srgb: psnr 31.105550054861723 ssim 0.99720774911357701
//   case 2 ssim L=2: 0.99744653187607057
// clang-format on

/// The test images of the numpy snippet: A1/B1 11x11x1, A2/B2 12x13x3, A3/B3 16x16x3.
struct Case {
  Image a, b;
};
Case make_case(int which) {
  auto build = [](int w, int h, int c, auto f) {
    Image img(w, h, c);
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x)
        for (int k = 0; k < c; ++k) img.at(x, y, k) = f(x, y, k);
    return img;
  };
  auto fl = [](int v) { return static_cast<float>(v); };
  switch (which) {
    case 1:
      return {
          build(11, 11, 1, [&](int x, int y, int) { return fl((x * 7 + y * 3) % 11) / 10.f; }),
          build(11, 11, 1, [&](int x, int y, int) { return fl((x * 5 + y * 2 + 3) % 13) / 12.f; })};
    case 2:
      return {build(12, 13, 3,
                    [&](int x, int y, int c) { return fl((x * x + 3 * y + 5 * c) % 17) / 16.f; }),
              build(12, 13, 3, [&](int x, int y, int c) {
                return fl((x * x + 3 * y + 5 * c) % 17) / 16.f + fl((x + 2 * y + c) % 5 - 2) / 64.f;
              })};
    default:
      return {build(16, 16, 3,
                    [&](int x, int y, int c) { return fl((x + 16 * y + 37 * c) % 256) / 255.f; }),
              build(16, 16, 3, [&](int x, int y, int c) {
                return fl((x * 3 + y * 5 + c * 7) % 256) / 255.f;
              })};
  }
}

Image scaled(const Image& img, float s) {
  Image out = img;
  for (float& v : out.values()) v *= s;
  return out;
}

// Both sides compute in double from the same float inputs, in different orders (the C++ SSIM
// filters separably): agreement to ~1e-15 is expected; 1e-12 leaves margin.
constexpr double kTol = 1e-12;

TEST(Metrics, MatchIndependentNumpyValues) {
  struct Expected {
    double mse, psnr, ssim, relmse;
  };
  const Expected expected[] = {
      {0.16528925527882671, 7.8175537706849187, -0.064647404621332588, 3.1343435014700196},
      {0.00048775958199786325, 33.117941901693804, 0.9974098472968973, 0.007700110260189923},
      {0.13378188129652582, 8.736027011105854, 0.33445907298822453, 1.650378382182377},
  };
  for (int which = 1; which <= 3; ++which) {
    Case c = make_case(which);
    const Expected& e = expected[which - 1];
    EXPECT_NEAR(mse(c.a, c.b), e.mse, kTol * e.mse) << which;
    EXPECT_NEAR(rmse(c.a, c.b), std::sqrt(e.mse), kTol) << which;
    EXPECT_NEAR(psnr(c.a, c.b), e.psnr, kTol * e.psnr) << which;
    EXPECT_NEAR(ssim(c.a, c.b), e.ssim, kTol) << which;
    EXPECT_NEAR(relmse(c.a, c.b), e.relmse, kTol * e.relmse) << which;
  }
  // HDR values (case 3 times 4): relMSE is not scale invariant, PSNR with peak 4 is.
  Case c = make_case(3);
  Image a4 = scaled(c.a, 4.f), b4 = scaled(c.b, 4.f);
  EXPECT_NEAR(mse(a4, b4), 2.1405101007444132, kTol * 2.14);
  EXPECT_NEAR(relmse(a4, b4), 2.1114101767870186, kTol * 2.11);
  EXPECT_NEAR(psnr(a4, b4, 4.0), 8.736027011105854, kTol * 8.7);
  // The dynamic range parameter L.
  Case c2 = make_case(2);
  SsimOptions l2;
  l2.dynamic_range = 2.0;
  EXPECT_NEAR(ssim(c2.a, c2.b, l2), 0.99744653187607057, kTol);
}

TEST(Metrics, ProtocolMetricsUseClampedSrgb) {
  Case c = make_case(2);  // b has values below 0 and above 1: the clamp matters
  // The C++ encoding runs in float (std::pow on floats), numpy's in double: encoded values
  // differ by about one float ulp (6e-8), which moves PSNR by ~1e-5 dB and SSIM by ~1e-7.
  EXPECT_NEAR(psnr_srgb(c.a, c.b), 31.105550054861723, 1e-3);
  EXPECT_NEAR(ssim_srgb(c.a, c.b), 0.99720774911357701, 1e-5);
  // Exactly the plain metrics on to_display() output with the clamp operator and exposure 0.
  Image da = to_display(c.a, ToneMapOptions{0.f, ToneMapOperator::Clamp});
  Image db = to_display(c.b, ToneMapOptions{0.f, ToneMapOperator::Clamp});
  EXPECT_EQ(psnr_srgb(c.a, c.b), psnr(da, db));
  EXPECT_EQ(ssim_srgb(c.a, c.b), ssim(da, db));
}

TEST(Metrics, IdentitiesAndSymmetry) {
  for (int which = 1; which <= 3; ++which) {
    Case c = make_case(which);
    EXPECT_EQ(mse(c.a, c.a), 0.0);
    EXPECT_EQ(psnr(c.a, c.a), std::numeric_limits<double>::infinity());
    EXPECT_EQ(psnr_srgb(c.b, c.b), std::numeric_limits<double>::infinity());
    EXPECT_NEAR(ssim(c.a, c.a), 1.0, 1e-15);
    EXPECT_NEAR(ssim(c.b, c.b), 1.0, 1e-15);
    EXPECT_EQ(ssim(c.a, c.b), ssim(c.b, c.a));  // exactly: the code is written symmetrically
    EXPECT_EQ(mse(c.a, c.b), mse(c.b, c.a));
    EXPECT_LT(ssim(c.a, c.b), 1.0);
  }
}

TEST(Metrics, ConstantOffsetComputedOnPaper) {
  // a = 0.5 and b = 0.625 everywhere (both exact in float), 16x16, L = 1.
  Image a(16, 16, 1, 0.5f), b(16, 16, 1, 0.625f);
  // MSE = 0.125^2 = 1/64; PSNR = 10 log10(64) dB.
  EXPECT_EQ(mse(a, b), 1.0 / 64.0);
  EXPECT_NEAR(psnr(a, b), 10.0 * std::log10(64.0), 1e-12);
  EXPECT_NEAR(psnr(a, b), 18.061799739838872, 1e-12);
  // Zero variances: SSIM is the luminance term alone,
  // (2 * 0.5 * 0.625 + C1) / (0.5^2 + 0.625^2 + C1) with C1 = (0.01)^2 = 1e-4:
  // 0.6251 / 0.640725 = 0.97561356...
  const double expected = (2 * 0.5 * 0.625 + 1e-4) / (0.25 + 0.390625 + 1e-4);
  EXPECT_NEAR(expected, 0.975613562, 1e-9);
  // The window weights sum to 1 only up to rounding, so the "zero" variances are ~1e-17.
  EXPECT_NEAR(ssim(a, b), expected, 1e-12);
  // relMSE with b as the test image and a as reference: 0.125^2 / (0.25 + 0.01).
  EXPECT_NEAR(relmse(b, a), 0.015625 / 0.26, 1e-15);
  EXPECT_NEAR(relmse(b, a, 1e-3), 0.015625 / 0.251, 1e-15);
}

TEST(Metrics, SsimMapCoversValidWindows) {
  Case c = make_case(2);  // 12x13: 2x3 windows of 11x11
  SsimResult r = ssim_map(c.a, c.b);
  ASSERT_EQ(r.map.width(), 2);
  ASSERT_EQ(r.map.height(), 3);
  ASSERT_EQ(r.map.channels(), 3);
  double sum = 0;
  for (float v : r.map.values()) {
    sum += v;
    EXPECT_LE(v, 1.f);
  }
  EXPECT_NEAR(sum / 18.0, r.mean, 1e-7);  // the map is float
  // 11x11 is exactly one window.
  Case one = make_case(1);
  SsimResult r1 = ssim_map(one.a, one.b);
  EXPECT_EQ(r1.map.width(), 1);
  EXPECT_EQ(r1.map.height(), 1);
  // Other window sizes follow the same valid-region rule.
  SsimOptions small;
  small.window = 7;
  small.sigma = 1.0;
  EXPECT_EQ(ssim_map(c.a, c.b, small).map.width(), 6);
}

TEST(Metrics, SsimIsIndependentOfTheThreadSchedule) {
  // Tall enough for several row blocks, which run in parallel.
  Image a(40, 150, 3), b(40, 150, 3);
  for (int y = 0; y < 150; ++y)
    for (int x = 0; x < 40; ++x)
      for (int c = 0; c < 3; ++c) {
        a.at(x, y, c) = static_cast<float>((x * 13 + y * 7 + c) % 29) / 28.f;
        b.at(x, y, c) = static_cast<float>((x * 11 + y * 5 + c * 3) % 31) / 30.f;
      }
  double first = ssim(a, b);
  for (int i = 0; i < 3; ++i) EXPECT_EQ(ssim(a, b), first);
}

TEST(Metrics, ErrorImagesAverageToTheMetrics) {
  Case c = make_case(3);
  Image sq = error_image(c.a, c.b, ErrorKind::Squared);
  Image rel = error_image(c.a, c.b, ErrorKind::Relative);
  Image ab = error_image(c.a, c.b, ErrorKind::Absolute);
  ASSERT_EQ(sq.channels(), 3);
  double s_sq = 0, s_rel = 0;
  for (size_t i = 0; i < sq.values().size(); ++i) {
    s_sq += sq.values()[i];
    s_rel += rel.values()[i];
    EXPECT_FLOAT_EQ(ab.values()[i], std::abs(c.a.values()[i] - c.b.values()[i]));
  }
  const double n = static_cast<double>(sq.values().size());
  EXPECT_NEAR(s_sq / n, mse(c.a, c.b), 1e-7 * mse(c.a, c.b));  // error images are float
  EXPECT_NEAR(s_rel / n, relmse(c.a, c.b), 1e-7 * relmse(c.a, c.b));
  EXPECT_EQ(to_string(ErrorKind::Relative), "relative");
}

TEST(Metrics, NonFiniteValuesAreNotHidden) {
  Case c = make_case(2);
  Image bad = c.a;
  bad.at(3, 3, 1) = std::nanf("");
  EXPECT_TRUE(std::isnan(mse(bad, c.b)));
  EXPECT_TRUE(std::isnan(ssim(bad, c.b)));
}

TEST(Metrics, ComputeMetricsReportsEverythingWithEps) {
  Case c = make_case(2);
  ImageMetrics m = compute_metrics(c.a, c.b);
  EXPECT_EQ(m.mse, mse(c.a, c.b));
  EXPECT_EQ(m.rmse, rmse(c.a, c.b));
  EXPECT_EQ(m.relmse, relmse(c.a, c.b));
  EXPECT_EQ(m.relmse_eps, 1e-2);
  EXPECT_EQ(m.psnr_srgb, psnr_srgb(c.a, c.b));
  EXPECT_EQ(m.ssim_srgb, ssim_srgb(c.a, c.b));
  EXPECT_NE(m.to_string().find("relMSE(eps=0.01)"), std::string::npos) << m.to_string();
  EXPECT_NE(m.to_string().find("PSNR(sRGB) 31.11 dB"), std::string::npos) << m.to_string();
  Json j = m.to_json();
  EXPECT_EQ(j.at("relmse_eps").as_number(), 0.01);
  EXPECT_EQ(j.at("psnr_srgb").as_number(), m.psnr_srgb);
  EXPECT_EQ(compute_metrics(c.a, c.b, 1e-3).relmse_eps, 1e-3);
}

TEST(Metrics, MismatchedOrTooSmallImagesAreInputErrors) {
  Image a(16, 16, 3), b(16, 15, 3), grey(16, 16, 1), tiny(10, 20, 1);
  NR_EXPECT_THROW_MSG(mse(a, b), InputError, "mse: images differ in size: 16x16 vs 16x15");
  NR_EXPECT_THROW_MSG(psnr(a, grey), InputError, "images differ in channel count: 3 vs 1");
  NR_EXPECT_THROW_MSG(ssim(a, b), InputError, "ssim: images differ in size");
  NR_EXPECT_THROW_MSG(relmse(a, grey), InputError, "relmse: images differ");
  NR_EXPECT_THROW_MSG(error_image(a, b, ErrorKind::Absolute), InputError, "differ in size");
  NR_EXPECT_THROW_MSG(ssim(tiny, tiny), InputError,
                      "ssim: image 10x20 is smaller than the 11x11 window");
  NR_EXPECT_THROW_MSG(mse(Image(), Image()), InputError, "mse: images are empty");
}

}  // namespace
}  // namespace nrlab
