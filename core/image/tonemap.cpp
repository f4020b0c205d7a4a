#include "core/image/tonemap.h"

#include <algorithm>
#include <cfloat>
#include <cmath>

#include "core/base/check.h"
#include "core/base/enum_table.h"
#include "core/base/format.h"
#include "core/image/color.h"

namespace nrlab {

namespace {

constexpr EnumTable<ToneMapOperator, 4> kOperators{{{{ToneMapOperator::Clamp, "clamp"},
                                                     {ToneMapOperator::Reinhard, "reinhard"},
                                                     {ToneMapOperator::ReinhardRgb, "reinhard_rgb"},
                                                     {ToneMapOperator::Aces, "aces"}}}};

/// Exposure beyond +-64 stops is a typo, not a choice: 2^64 already turns the faintest
/// representable radiance into white. The bound also keeps 2^ev * FLT_MAX finite in double.
constexpr float kMaxExposureStops = 64.f;

/// NaN and negatives become 0 (not displayable); +Inf becomes FLT_MAX, which every operator
/// maps to white, so the double arithmetic that follows never sees Inf - Inf or Inf / Inf.
double sanitize(float v) {
  return v > 0.f ? std::min(static_cast<double>(v), static_cast<double>(FLT_MAX)) : 0.0;
}

/// Alpha: clamped to [0, 1], NaN as 0 (fully transparent rather than an undefined mask).
float unit_alpha(float a) {
  return a > 0.f ? std::min(a, 1.f) : 0.f;
}

/// Maps the first `n` (1 to 3) colour values of `c` in place.
void map_colour(float* c, int n, double scale, ToneMapOperator op) {
  double x[3];
  for (int i = 0; i < n; ++i) x[i] = sanitize(c[i]) * scale;
  if (op == ToneMapOperator::Reinhard && n == 3) {
    // Luminance-preserving: every channel divided by (1 + L).
    double l = 0.2126 * x[0] + 0.7152 * x[1] + 0.0722 * x[2];
    for (int i = 0; i < 3; ++i) c[i] = static_cast<float>(std::min(1.0, x[i] / (1.0 + l)));
    return;
  }
  for (int i = 0; i < n; ++i) c[i] = static_cast<float>(tonemap_curve(op, x[i]));
}

/// tonemap() on every pixel, then the sRGB encoding of colour channels when `encode`.
Image map_image(const Image& linear, const ToneMapOptions& options, bool encode) {
  Image out = linear;
  const int channels = linear.channels();
  const int n_colour = std::min(channels, 3);
  const double scale = exposure_scale(options.exposure);
  float* p = out.data();
  for (size_t i = 0; i < out.pixel_count(); ++i, p += channels) {
    map_colour(p, n_colour, scale, options.op);
    if (encode)
      for (int c = 0; c < n_colour; ++c) p[c] = linear_to_srgb(p[c]);
    if (channels == 4) p[3] = unit_alpha(p[3]);
  }
  return out;
}

}  // namespace

std::string_view to_string(ToneMapOperator op) {
  return kOperators.name(op);
}

const std::vector<std::string>& tonemap_operator_names() {
  static const std::vector<std::string> names = kOperators.names();
  return names;
}

ToneMapOperator tonemap_operator_from_name(std::string_view name) {
  const std::optional<ToneMapOperator> op = kOperators.find(name);
  NR_CHECK_MSG(op.has_value(), "unknown tone mapping operator '{}'", name);
  return *op;
}

ToneMapOptions ToneMapOptions::from_config(const Config& cfg) {
  ToneMapOptions options;
  options.exposure = cfg.get<float>("exposure", 0.f);
  if (!std::isfinite(options.exposure) || std::abs(options.exposure) > kMaxExposureStops)
    cfg.fail("exposure", format("exposure must be a finite number of stops in [-{}, {}], got {}",
                                kMaxExposureStops, kMaxExposureStops, options.exposure));
  options.op = read_enum(cfg, "tonemap", options.op, kOperators);
  return options;
}

std::string ToneMapOptions::to_string() const {
  return format("ToneMapOptions(exposure={}, tonemap={})", exposure, nrlab::to_string(op));
}

double exposure_scale(float ev) {
  return std::exp2(static_cast<double>(ev));
}

double tonemap_curve(ToneMapOperator op, double x) {
  switch (op) {
    case ToneMapOperator::Clamp:
      return std::clamp(x, 0.0, 1.0);
    case ToneMapOperator::Reinhard:
    case ToneMapOperator::ReinhardRgb:
      return x / (1.0 + x);
    case ToneMapOperator::Aces: {
      // Narkowicz's coefficients; the curve tends to 2.51 / 2.43 > 1, hence the clamp.
      constexpr double a = 2.51, b = 0.03, c = 2.43, d = 0.59, e = 0.14;
      return std::clamp((x * (a * x + b)) / (x * (c * x + d) + e), 0.0, 1.0);
    }
  }
  return 0.0;
}

Rgb tonemap(const Rgb& linear, const ToneMapOptions& options) {
  float c[3] = {linear.x, linear.y, linear.z};
  map_colour(c, 3, exposure_scale(options.exposure), options.op);
  return {c[0], c[1], c[2]};
}

Image tonemap(const Image& linear, const ToneMapOptions& options) {
  return map_image(linear, options, false);
}

Image to_display(const Image& linear, const ToneMapOptions& options) {
  return map_image(linear, options, true);
}

}  // namespace nrlab
