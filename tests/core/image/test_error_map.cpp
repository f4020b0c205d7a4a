// Tests for core/image/error_map: colour map control points, error reduction, scales (given
// and automatic), non-finite errors, the colour bar, and a PNG round trip of a map.
// nrlab-test-labels: unit
#include <cmath>
#include <limits>

#include "core/base/error.h"
#include "core/image/color.h"
#include "core/image/error_map.h"
#include "core/image/image_io.h"
#include "tests/testing/testing.h"

namespace nrlab {
namespace {

void expect_rgb_near(const Rgb& a, const Rgb& b, float tol) {
  EXPECT_NEAR(a.x, b.x, tol);
  EXPECT_NEAR(a.y, b.y, tol);
  EXPECT_NEAR(a.z, b.z, tol);
}

TEST(ColorMaps, MatchPublishedEndpointsAndMidpoint) {
  // matplotlib's _viridis_data / _magma_data entries 0, 128 and 255.
  expect_rgb_near(color_map_srgb(ColorMap::Viridis, 0.f), Rgb(0.267004f, 0.004874f, 0.329415f),
                  1e-6f);
  expect_rgb_near(color_map_srgb(ColorMap::Viridis, 0.5f), Rgb(0.127568f, 0.566949f, 0.550556f),
                  1e-6f);
  expect_rgb_near(color_map_srgb(ColorMap::Viridis, 1.f), Rgb(0.993248f, 0.906157f, 0.143936f),
                  1e-6f);
  expect_rgb_near(color_map_srgb(ColorMap::Magma, 0.f), Rgb(0.001462f, 0.000466f, 0.013866f),
                  1e-6f);
  expect_rgb_near(color_map_srgb(ColorMap::Magma, 1.f), Rgb(0.987053f, 0.991438f, 0.749504f),
                  1e-6f);
  // Between control points: linear interpolation in the encoded values. Entry 4 of 33
  // (t = 0.125) is table entry 32; t = 0.140625 lies halfway to entry 40.
  Rgb mid = color_map_srgb(ColorMap::Viridis, 0.140625f);
  expect_rgb_near(mid,
                  Rgb(0.5f * (0.278826f + 0.270595f), 0.5f * (0.175490f + 0.214069f),
                      0.5f * (0.483397f + 0.507052f)),
                  1e-6f);
  // Out of range and NaN.
  EXPECT_EQ(color_map_srgb(ColorMap::Viridis, -3.f), color_map_srgb(ColorMap::Viridis, 0.f));
  EXPECT_EQ(color_map_srgb(ColorMap::Viridis, 7.f), color_map_srgb(ColorMap::Viridis, 1.f));
  EXPECT_EQ(color_map_srgb(ColorMap::Magma, std::nanf("")), color_map_srgb(ColorMap::Magma, 1.f));
  // The linear form is the decoded encoded form.
  Rgb enc = color_map_srgb(ColorMap::Magma, 0.3f);
  EXPECT_EQ(color_map_linear(ColorMap::Magma, 0.3f), srgb_to_linear(enc));
  for (const std::string& name : color_map_names())
    EXPECT_EQ(to_string(color_map_from_name(name)), name);
}

TEST(ColorMaps, LuminanceIncreasesMonotonically) {
  // Both maps were designed with monotonically increasing lightness.
  for (const std::string& name : color_map_names()) {
    ColorMap map = color_map_from_name(name);
    float previous = -1.f;
    for (int i = 0; i <= 512; ++i) {
      float l = luminance(color_map_linear(map, static_cast<float>(i) / 512.f));
      EXPECT_GT(l, previous) << name << " " << i;
      previous = l;
    }
  }
}

TEST(ErrorMap, GivenScaleMapsErrorsLinearly) {
  Image ref(4, 1, 3, 0.5f), test = ref;
  test.set_rgb(1, 0, Rgb(0.6f, 0.5f, 0.5f));  // error 0.1 in red
  test.set_rgb(2, 0, Rgb(0.5f, 0.5f, 0.9f));  // error 0.4 in blue
  test.set_rgb(3, 0, Rgb(1.5f));              // error 1 everywhere: beyond the scale
  ErrorMapOptions o;
  o.max_value = 0.4;
  o.reduce = ErrorReduce::MaxChannel;
  ErrorMap m = error_map(test, ref, o);
  EXPECT_FALSE(m.automatic);
  EXPECT_EQ(m.max_value, 0.4);
  ASSERT_EQ(m.image.channels(), 3);
  expect_rgb_near(m.image.rgb(0, 0), color_map_linear(ColorMap::Viridis, 0.f), 1e-6f);
  expect_rgb_near(m.image.rgb(1, 0), color_map_linear(ColorMap::Viridis, 0.25f), 1e-5f);
  expect_rgb_near(m.image.rgb(2, 0), color_map_linear(ColorMap::Viridis, 1.f), 1e-5f);
  expect_rgb_near(m.image.rgb(3, 0), color_map_linear(ColorMap::Viridis, 1.f), 1e-6f);
  EXPECT_EQ(m.to_string(), "absolute error (max), viridis, 0 .. 0.4");

  // Luminance reduction weights the channel errors by Rec.709.
  o.reduce = ErrorReduce::Luminance;
  Image e = pixel_errors(test, ref, o);
  EXPECT_NEAR(e.at(1, 0, 0), 0.2126f * 0.1f, 1e-6f);
  EXPECT_NEAR(e.at(2, 0, 0), 0.0722f * 0.4f, 1e-6f);
}

TEST(ErrorMap, AutomaticScaleIsAPercentile) {
  // 100 pixels with errors 0.01, 0.02, ..., 1.00 and one firefly of 50.
  Image ref(101, 1, 1, 0.f), test = ref;
  for (int i = 0; i < 100; ++i) test.at(i, 0, 0) = 0.01f * static_cast<float>(i + 1);
  test.at(100, 0, 0) = 50.f;
  ErrorMap m = error_map(test, ref);
  EXPECT_TRUE(m.automatic);
  // Nearest rank: ceil(0.99 * 101) = 100th smallest value = 1.00.
  EXPECT_NEAR(m.max_value, 1.0, 1e-6);
  EXPECT_NE(m.to_string().find("(99th percentile)"), std::string::npos) << m.to_string();
  ErrorMapOptions p50;
  p50.percentile = 50.0;
  EXPECT_NEAR(error_map(test, ref, p50).max_value, 0.51, 1e-6);  // ceil(50.5) = 51st value
}

TEST(ErrorMap, ZeroErrorsAndMostlyZeroErrors) {
  Image a(8, 8, 3, 0.25f);
  ErrorMap same = error_map(a, a);
  EXPECT_EQ(same.max_value, 1.0);  // nothing to scale: any positive maximum maps 0 to the bottom
  for (int y = 0; y < 8; ++y)
    for (int x = 0; x < 8; ++x)
      EXPECT_EQ(same.image.rgb(x, y), color_map_linear(ColorMap::Viridis, 0.f));
  // One wrong pixel of 64: the 99th percentile is 0, so the largest error is the scale.
  Image b = a;
  b.set_rgb(3, 3, Rgb(0.75f));
  ErrorMap one = error_map(b, a);
  EXPECT_NEAR(one.max_value, 0.5, 1e-6);
  EXPECT_EQ(one.image.rgb(3, 3), color_map_linear(ColorMap::Viridis, 1.f));
}

TEST(ErrorMap, NonFiniteErrorsShowTheTopColourAndDoNotSetTheScale) {
  Image ref(10, 10, 3, 0.5f), test = ref;
  for (int x = 0; x < 10; ++x) test.set_rgb(x, 0, Rgb(0.5f + 0.01f * static_cast<float>(x)));
  test.at(4, 4, 1) = std::nanf("");
  test.at(5, 5, 2) = std::numeric_limits<float>::infinity();
  ErrorMap m = error_map(test, ref, ErrorMapOptions{ErrorKind::Squared, ErrorReduce::MaxChannel});
  EXPECT_TRUE(std::isfinite(m.max_value));
  EXPECT_GT(m.max_value, 0.0);
  EXPECT_EQ(m.image.rgb(4, 4), color_map_linear(ColorMap::Viridis, 1.f));
  EXPECT_EQ(m.image.rgb(5, 5), color_map_linear(ColorMap::Viridis, 1.f));
  EXPECT_TRUE(m.image.all_finite());
  EXPECT_TRUE(std::isnan(pixel_errors(test, ref, m.options).at(4, 4, 0)));
}

TEST(ErrorMap, RelativeErrorsAndAlphaIsIgnored) {
  Image ref(2, 1, 4, 1.f), test = ref;
  test.set_rgb(0, 0, Rgb(2.f));  // relative squared error 1 / (1 + eps) in each colour channel
  test.at(1, 0, 3) = 0.f;        // alpha differs: not part of the error map
  ErrorMapOptions o;
  o.kind = ErrorKind::Relative;
  Image e = pixel_errors(test, ref, o);
  EXPECT_NEAR(e.at(0, 0, 0), 1.0 / 1.01, 1e-6);
  EXPECT_EQ(e.at(1, 0, 0), 0.f);
  NR_EXPECT_THROW_MSG(error_map(test, Image(3, 1, 4)), InputError, "differ in size");
}

TEST(ErrorMap, ColorBarSpansTheMap) {
  Image bar = color_bar(ColorMap::Magma, 64, 8);
  ASSERT_EQ(bar.width(), 64);
  ASSERT_EQ(bar.height(), 8);
  ASSERT_EQ(bar.channels(), 3);
  EXPECT_EQ(bar.rgb(0, 5), color_map_linear(ColorMap::Magma, 0.f));
  EXPECT_EQ(bar.rgb(63, 0), color_map_linear(ColorMap::Magma, 1.f));
  EXPECT_EQ(bar.rgb(21, 0), color_map_linear(ColorMap::Magma, 21.f / 63.f));
  EXPECT_EQ(bar.rgb(21, 0), bar.rgb(21, 7));
}

TEST(ErrorMap, PngOfAMapHoldsThePublishedColours) {
  testing::ScratchDir dir;
  Image bar = color_bar(ColorMap::Viridis, 33, 2);
  write_image(dir / "bar.png", bar);
  Image stored = read_image(dir / "bar.png", ReadOptions{LdrEncoding::Raw});
  // Column 16 is t = 0.5, table entry 128: (0.127568, 0.566949, 0.550556) within 8-bit rounding.
  expect_rgb_near(stored.rgb(16, 1), Rgb(0.127568f, 0.566949f, 0.550556f), 0.5f / 255.f + 1e-5f);
  expect_rgb_near(stored.rgb(0, 0), Rgb(0.267004f, 0.004874f, 0.329415f), 0.5f / 255.f + 1e-5f);
}

}  // namespace
}  // namespace nrlab
