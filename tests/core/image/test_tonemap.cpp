// Tests for core/image/tonemap and the sRGB curve it ends with: known values, exposure,
// monotonicity, ranges, non-finite inputs and the config reader.
// nrlab-test-labels: unit
#include <cmath>
#include <limits>

#include "core/base/error.h"
#include "core/config/config.h"
#include "core/image/color.h"
#include "core/image/tonemap.h"
#include "tests/testing/testing.h"

namespace nrlab {
namespace {

ToneMapOptions options(ToneMapOperator op, float exposure = 0.f) {
  return ToneMapOptions{exposure, op};
}

TEST(Srgb, CurveAtKnownPoints) {
  // IEC 61966-2-1: linear segment below 0.0031308, 1.055 x^(1/2.4) - 0.055 above.
  EXPECT_EQ(linear_to_srgb(0.f), 0.f);
  EXPECT_FLOAT_EQ(linear_to_srgb(1.f), 1.f);
  EXPECT_NEAR(linear_to_srgb(0.0031308f), 0.04045f, 1e-5f);  // the two pieces meet
  EXPECT_NEAR(linear_to_srgb(0.001f), 0.01292f, 1e-7f);
  EXPECT_NEAR(linear_to_srgb(0.18f), 0.4613561f, 1e-6f);
  EXPECT_NEAR(linear_to_srgb(0.5f), 0.7353570f, 1e-6f);
  EXPECT_NEAR(srgb_to_linear(0.5f), 0.2140411f, 1e-6f);
  EXPECT_NEAR(srgb_to_linear(0.04045f), 0.0031308f, 1e-7f);
  for (float v = 0.f; v <= 1.f; v += 1.f / 64.f)
    EXPECT_NEAR(srgb_to_linear(linear_to_srgb(v)), v, 1e-6f);
  EXPECT_EQ(linear_to_srgb8(0.5f), 188);
  EXPECT_EQ(linear_to_srgb8(std::nanf("")), 0);
  EXPECT_EQ(linear_to_srgb8(std::numeric_limits<float>::infinity()), 255);
}

TEST(ToneMap, OperatorNamesRoundTrip) {
  EXPECT_EQ(tonemap_operator_names(),
            (std::vector<std::string>{"clamp", "reinhard", "reinhard_rgb", "aces"}));
  for (const std::string& name : tonemap_operator_names())
    EXPECT_EQ(to_string(tonemap_operator_from_name(name)), name);
  EXPECT_THROW(tonemap_operator_from_name("filmic"), InternalError);
}

TEST(ToneMap, CurvesAtKnownPoints) {
  EXPECT_EQ(tonemap_curve(ToneMapOperator::Clamp, 0.25), 0.25);
  EXPECT_EQ(tonemap_curve(ToneMapOperator::Clamp, 7.0), 1.0);
  EXPECT_EQ(tonemap_curve(ToneMapOperator::ReinhardRgb, 1.0), 0.5);
  EXPECT_EQ(tonemap_curve(ToneMapOperator::ReinhardRgb, 3.0), 0.75);
  EXPECT_EQ(tonemap_curve(ToneMapOperator::Aces, 0.0), 0.0);
  // (2.51 + 0.03) / (2.43 + 0.59 + 0.14) = 2.54 / 3.16: "1 maps to about 0.8".
  EXPECT_DOUBLE_EQ(tonemap_curve(ToneMapOperator::Aces, 1.0), 2.54 / 3.16);
  // x = 0.18: 0.18 (0.4518 + 0.03) / (0.18 (0.4374 + 0.59) + 0.14) = 0.086724 / 0.324932.
  EXPECT_NEAR(tonemap_curve(ToneMapOperator::Aces, 0.18), 0.086724 / 0.324932, 1e-12);
  EXPECT_EQ(tonemap_curve(ToneMapOperator::Aces, 1e6),
            1.0);  // the fit tends to 2.51 / 2.43: clamped
}

TEST(ToneMap, EveryOperatorIsMonotoneAndInUnitRange) {
  for (const std::string& name : tonemap_operator_names()) {
    ToneMapOperator op = tonemap_operator_from_name(name);
    double previous = -1.0;
    for (int i = 0; i <= 4000; ++i) {
      double x = std::pow(10.0, -4.0 + 8.0 * i / 4000.0);  // 1e-4 .. 1e4, log spaced
      double y = tonemap_curve(op, x);
      EXPECT_GE(y, previous) << name << " x=" << x;
      EXPECT_GE(y, 0.0);
      EXPECT_LE(y, 1.0);
      previous = y;
    }
    // The whole display chain is monotone too.
    float prev = -1.f;
    for (int i = 0; i <= 1000; ++i) {
      Image img(1, 1, 1, 0.01f * static_cast<float>(i));
      float v = to_display(img, options(op)).at(0, 0, 0);
      EXPECT_GE(v, prev) << name;
      prev = v;
    }
  }
}

TEST(ToneMap, ExposureIsStops) {
  EXPECT_EQ(exposure_scale(0.f), 1.0);
  EXPECT_EQ(exposure_scale(1.f), 2.0);
  EXPECT_EQ(exposure_scale(-2.f), 0.25);
  // +1 stop on x is the same as the operator on 2x, for every operator.
  for (const std::string& name : tonemap_operator_names()) {
    ToneMapOperator op = tonemap_operator_from_name(name);
    for (float x : {0.01f, 0.1f, 0.3f, 0.45f, 2.f, 10.f}) {
      Rgb a = tonemap(Rgb(x, 0.5f * x, 0.25f * x), options(op, 1.f));
      Rgb b = tonemap(Rgb(2.f * x, x, 0.5f * x), options(op, 0.f));
      EXPECT_EQ(a, b) << name << " " << x;
    }
  }
  // With the clamp operator, exposure doubles values below the clip point exactly.
  EXPECT_EQ(tonemap(Rgb(0.125f, 0.25f, 0.375f), options(ToneMapOperator::Clamp, 1.f)),
            Rgb(0.25f, 0.5f, 0.75f));
  EXPECT_EQ(tonemap(Rgb(0.75f), options(ToneMapOperator::Clamp, 1.f)), Rgb(1.f));
}

TEST(ToneMap, ReinhardPreservesLuminanceRatioAndHue) {
  Rgb c(2.f, 1.f, 0.5f);
  Rgb t = tonemap(c, options(ToneMapOperator::Reinhard));
  double l = 0.2126 * 2.0 + 0.7152 * 1.0 + 0.0722 * 0.5;
  EXPECT_NEAR(luminance(t), l / (1.0 + l), 1e-6);
  EXPECT_NEAR(t.x / t.y, 2.f, 1e-6f);  // channel ratios kept
  EXPECT_NEAR(t.y / t.z, 2.f, 1e-6f);
  // Per channel: each one through x / (1 + x).
  Rgb p = tonemap(c, options(ToneMapOperator::ReinhardRgb));
  EXPECT_FLOAT_EQ(p.x, 2.f / 3.f);
  EXPECT_FLOAT_EQ(p.y, 0.5f);
  EXPECT_FLOAT_EQ(p.z, 0.5f / 1.5f);
  // A saturated colour may exceed 1 in one channel before the final clamp.
  EXPECT_EQ(tonemap(Rgb(10.f, 0.f, 0.f), options(ToneMapOperator::Reinhard)).x, 1.f);
}

TEST(ToneMap, ToDisplayEncodesSrgbAndKeepsAlpha) {
  Image img(3, 1, 4);
  img.at(0, 0, 0) = 0.5f;
  img.at(0, 0, 1) = 0.18f;
  img.at(0, 0, 2) = 4.f;
  img.at(0, 0, 3) = 0.5f;  // alpha: untouched by exposure, operator and encoding
  img.at(1, 0, 3) = 2.f;   // clamped
  img.at(2, 0, 3) = std::nanf("");
  Image d = to_display(img, options(ToneMapOperator::Clamp));
  ASSERT_EQ(d.channels(), 4);
  EXPECT_FLOAT_EQ(d.at(0, 0, 0), linear_to_srgb(0.5f));
  EXPECT_FLOAT_EQ(d.at(0, 0, 1), linear_to_srgb(0.18f));
  // White encodes to 1 - 2^-24: 1.055f - 0.055f does not round to 1 in float.
  EXPECT_FLOAT_EQ(d.at(0, 0, 2), 1.f);
  EXPECT_EQ(d.at(0, 0, 3), 0.5f);
  EXPECT_EQ(d.at(1, 0, 3), 1.f);
  EXPECT_EQ(d.at(2, 0, 3), 0.f);
  Image with_exposure = to_display(img, options(ToneMapOperator::Clamp, 2.f));
  EXPECT_EQ(with_exposure.at(0, 0, 3), 0.5f);
  EXPECT_FLOAT_EQ(with_exposure.at(0, 0, 0), 1.f);  // 0.5 * 4 clipped
  // tonemap() is the same chain without the encoding.
  Image linear = tonemap(img, options(ToneMapOperator::Aces));
  Image display = to_display(img, options(ToneMapOperator::Aces));
  for (int c = 0; c < 3; ++c)
    EXPECT_FLOAT_EQ(display.at(0, 0, c), linear_to_srgb(linear.at(0, 0, c)));
}

TEST(ToneMap, NonFiniteAndNegativeInputsAreSafe) {
  const float inf = std::numeric_limits<float>::infinity();
  for (const std::string& name : tonemap_operator_names()) {
    ToneMapOperator op = tonemap_operator_from_name(name);
    Image img(5, 1, 3, 0.25f);
    img.at(0, 0, 0) = std::nanf("");
    img.at(1, 0, 0) = inf;
    img.at(2, 0, 0) = -inf;
    img.at(3, 0, 0) = -1.f;
    img.at(4, 0, 0) = std::numeric_limits<float>::max();
    for (float ev : {0.f, 64.f}) {
      Image d = to_display(img, options(op, ev));
      for (float v : d.values()) {
        EXPECT_TRUE(std::isfinite(v)) << name;
        EXPECT_GE(v, 0.f);
        EXPECT_LE(v, 1.f);
      }
      EXPECT_EQ(d.at(0, 0, 0), 0.f) << name;  // NaN -> black
      EXPECT_EQ(d.at(2, 0, 0), 0.f) << name;
      EXPECT_EQ(d.at(3, 0, 0), 0.f) << name;
      EXPECT_FLOAT_EQ(d.at(1, 0, 0), 1.f) << name;  // +Inf -> white
      EXPECT_FLOAT_EQ(d.at(4, 0, 0), 1.f) << name;
    }
  }
}

TEST(ToneMap, GreyImagesAreMappedPerChannel) {
  Image grey(1, 1, 1, 1.f);
  EXPECT_FLOAT_EQ(tonemap(grey, options(ToneMapOperator::Reinhard)).at(0, 0, 0), 0.5f);
  Image two(1, 1, 2, 3.f);
  Image t = tonemap(two, options(ToneMapOperator::Reinhard));
  EXPECT_FLOAT_EQ(t.at(0, 0, 0), 0.75f);
  EXPECT_FLOAT_EQ(t.at(0, 0, 1), 0.75f);  // a 2-channel image has no alpha
}

TEST(ToneMap, FromConfig) {
  Config cfg = Config::parse("exposure: 1.5\ntonemap: aces\n", "display.yaml", "render");
  ToneMapOptions o = ToneMapOptions::from_config(cfg);
  EXPECT_EQ(o.exposure, 1.5f);
  EXPECT_EQ(o.op, ToneMapOperator::Aces);
  EXPECT_NO_THROW(cfg.check_unused());
  EXPECT_EQ(o.to_string(), "ToneMapOptions(exposure=1.5, tonemap=aces)");

  ToneMapOptions d = ToneMapOptions::from_config(Config::parse("{}", "d.yaml", "render"));
  EXPECT_EQ(d.exposure, 0.f);
  EXPECT_EQ(d.op, ToneMapOperator::Clamp);

  NR_EXPECT_THROW_MSG(
      ToneMapOptions::from_config(Config::parse("tonemap: reinhart\n", "t.yaml", "render")),
      ConfigError, "t.yaml:1");
  NR_EXPECT_THROW_MSG(
      ToneMapOptions::from_config(Config::parse("tonemap: reinhart\n", "t.yaml", "render")),
      ConfigError, "did you mean 'reinhard'");
  NR_EXPECT_THROW_MSG(
      ToneMapOptions::from_config(Config::parse("exposure: 100\n", "e.yaml", "render")),
      ConfigError, "e.yaml:1");
  NR_EXPECT_THROW_MSG(
      ToneMapOptions::from_config(Config::parse("exposure: inf\n", "e.yaml", "render")),
      ConfigError, "exposure must be a finite number of stops in [-64, 64]");
  NR_EXPECT_THROW_MSG(
      ToneMapOptions::from_config(Config::parse("exposure: bright\n", "e.yaml", "render")),
      ConfigError, "e.yaml:1");
}

}  // namespace
}  // namespace nrlab
