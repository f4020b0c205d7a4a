#include "core/image/error_map.h"

#include <algorithm>
#include <cmath>

#include "core/base/check.h"
#include "core/base/error.h"
#include "core/base/format.h"
#include "core/image/color.h"

namespace nrlab {

namespace {

// Control points of the published colour maps, sRGB-encoded: entries 0, 8, 16, ..., 128, 135,
// 143, ..., 255 (round(i * 255 / 32)) of the 256-entry tables `_viridis_data` and `_magma_data`
// in matplotlib's lib/matplotlib/_cm_listed.py (matplotlib 3.6; maps designed by Stéfan van
// der Walt and Nathaniel J. Smith, 2015, published under CC0 at https://bids.github.io/colormap/),
// treated as equally spaced at t = i / 32. Piecewise-linear
// interpolation between them differs from the full tables by at most 1.7/255 (viridis) and
// 1.2/255 (magma) in any channel.
constexpr int kControlPoints = 33;
// clang-format off
constexpr float kViridis[kControlPoints][3] = {
    {0.267004f, 0.004874f, 0.329415f}, {0.277018f, 0.050344f, 0.375715f},
    {0.282327f, 0.094955f, 0.417331f}, {0.282884f, 0.135920f, 0.453427f},
    {0.278826f, 0.175490f, 0.483397f}, {0.270595f, 0.214069f, 0.507052f},
    {0.258965f, 0.251537f, 0.524736f}, {0.244972f, 0.287675f, 0.537260f},
    {0.229739f, 0.322361f, 0.545706f}, {0.214298f, 0.355619f, 0.551184f},
    {0.199430f, 0.387607f, 0.554642f}, {0.185556f, 0.418570f, 0.556753f},
    {0.172719f, 0.448791f, 0.557885f}, {0.160665f, 0.478540f, 0.558115f},
    {0.149039f, 0.508051f, 0.557250f}, {0.137770f, 0.537492f, 0.554906f},
    {0.127568f, 0.566949f, 0.550556f}, {0.121148f, 0.592739f, 0.544641f},
    {0.120081f, 0.622161f, 0.534946f}, {0.130067f, 0.651384f, 0.521608f},
    {0.153894f, 0.680203f, 0.504172f}, {0.191090f, 0.708366f, 0.482284f},
    {0.239374f, 0.735588f, 0.455688f}, {0.296479f, 0.761561f, 0.424223f},
    {0.360741f, 0.785964f, 0.387814f}, {0.430983f, 0.808473f, 0.346476f},
    {0.506271f, 0.828786f, 0.300362f}, {0.585678f, 0.846661f, 0.249897f},
    {0.668054f, 0.861999f, 0.196293f}, {0.751884f, 0.874951f, 0.143228f},
    {0.835270f, 0.886029f, 0.102646f}, {0.916242f, 0.896091f, 0.100717f},
    {0.993248f, 0.906157f, 0.143936f},
};
constexpr float kMagma[kControlPoints][3] = {
    {0.001462f, 0.000466f, 0.013866f}, {0.013708f, 0.011771f, 0.068667f},
    {0.039608f, 0.031090f, 0.133515f}, {0.074257f, 0.052017f, 0.202660f},
    {0.113094f, 0.065492f, 0.276784f}, {0.159018f, 0.068354f, 0.352688f},
    {0.211718f, 0.061992f, 0.418647f}, {0.265447f, 0.060237f, 0.461840f},
    {0.316654f, 0.071690f, 0.485380f}, {0.366012f, 0.090314f, 0.497960f},
    {0.414709f, 0.110431f, 0.504662f}, {0.463508f, 0.129893f, 0.507652f},
    {0.512831f, 0.148179f, 0.507648f}, {0.562866f, 0.165368f, 0.504692f},
    {0.613617f, 0.181811f, 0.498536f}, {0.664915f, 0.198075f, 0.488836f},
    {0.716387f, 0.214982f, 0.475290f}, {0.761077f, 0.231214f, 0.460162f},
    {0.810855f, 0.252861f, 0.439305f}, {0.857763f, 0.279857f, 0.415496f},
    {0.899552f, 0.314616f, 0.391037f}, {0.933606f, 0.358764f, 0.370541f},
    {0.958464f, 0.411324f, 0.360014f}, {0.975082f, 0.468861f, 0.363111f},
    {0.985693f, 0.528148f, 0.379371f}, {0.992196f, 0.587502f, 0.406299f},
    {0.995810f, 0.646344f, 0.441361f}, {0.997254f, 0.704611f, 0.482635f},
    {0.997019f, 0.762398f, 0.528821f}, {0.995424f, 0.819875f, 0.579140f},
    {0.992831f, 0.877168f, 0.633109f}, {0.989815f, 0.934329f, 0.690198f},
    {0.987053f, 0.991438f, 0.749504f},
};
// clang-format on

using ControlPoints = float[kControlPoints][3];

const ControlPoints& control_points(ColorMap map) {
  return map == ColorMap::Magma ? kMagma : kViridis;
}

/// Nearest-rank percentile of `values` (reordered): the smallest v with at least p% of the
/// values <= v.
float percentile(std::vector<float>& values, double p) {
  const size_t n = values.size();
  auto rank = static_cast<size_t>(std::ceil(p / 100.0 * static_cast<double>(n)));
  size_t k = std::clamp<size_t>(rank, 1, n) - 1;
  std::nth_element(values.begin(), values.begin() + static_cast<std::ptrdiff_t>(k), values.end());
  return values[k];
}

/// Reduces the colour-channel errors of one pixel; a non-finite error is kept (NaN first).
float reduce_pixel(const float* e, int n_colour, ErrorReduce reduce) {
  for (int c = 0; c < n_colour; ++c)
    if (std::isnan(e[c])) return e[c];
  if (n_colour < 3) {
    float m = e[0];
    for (int c = 1; c < n_colour; ++c) m = std::max(m, e[c]);
    return reduce == ErrorReduce::Luminance ? (n_colour == 1 ? e[0] : 0.5f * (e[0] + e[1])) : m;
  }
  if (reduce == ErrorReduce::Luminance) return luminance(Rgb(e[0], e[1], e[2]));
  return std::max({e[0], e[1], e[2]});
}

}  // namespace

std::string_view to_string(ColorMap map) {
  return map == ColorMap::Magma ? "magma" : "viridis";
}

const std::vector<std::string>& color_map_names() {
  static const std::vector<std::string> names = {"viridis", "magma"};
  return names;
}

ColorMap color_map_from_name(std::string_view name) {
  if (name == "viridis") return ColorMap::Viridis;
  if (name == "magma") return ColorMap::Magma;
  NR_CHECK_MSG(false, "unknown colour map '{}'", name);
  return ColorMap::Viridis;
}

Rgb color_map_srgb(ColorMap map, float t) {
  // NaN is "off the scale": the top colour, like any error beyond max_value.
  t = std::isnan(t) ? 1.f : std::clamp(t, 0.f, 1.f);
  const ControlPoints& points = control_points(map);
  float s = t * static_cast<float>(kControlPoints - 1);
  int i = std::min(static_cast<int>(s), kControlPoints - 2);
  float f = s - static_cast<float>(i);
  const float* p0 = points[i];
  const float* p1 = points[i + 1];
  return {lerp(f, p0[0], p1[0]), lerp(f, p0[1], p1[1]), lerp(f, p0[2], p1[2])};
}

Rgb color_map_linear(ColorMap map, float t) {
  return srgb_to_linear(color_map_srgb(map, t));
}

std::string_view to_string(ErrorReduce reduce) {
  return reduce == ErrorReduce::Luminance ? "luminance" : "max";
}

std::string ErrorMapOptions::to_string() const {
  return format("ErrorMapOptions(kind={}, reduce={}, map={}, max_value={}, percentile={}, eps={})",
                nrlab::to_string(kind), nrlab::to_string(reduce), nrlab::to_string(map), max_value,
                percentile, eps);
}

std::string ErrorMap::to_string() const {
  std::string how = automatic ? format(" ({}th percentile)", options.percentile) : std::string();
  return format("{} error ({}), {}, 0 .. {:.4g}{}", nrlab::to_string(options.kind),
                nrlab::to_string(options.reduce), nrlab::to_string(options.map), max_value, how);
}

Image pixel_errors(const Image& test, const Image& reference, const ErrorMapOptions& options) {
  Image per_channel = error_image(test, reference, options.kind, options.eps);
  const int channels = per_channel.channels();
  const int n_colour = std::min(channels, 3);
  Image out(per_channel.width(), per_channel.height(), 1);
  const float* e = per_channel.data();
  for (size_t i = 0; i < out.pixel_count(); ++i, e += channels)
    out.values()[i] = reduce_pixel(e, n_colour, options.reduce);
  return out;
}

ErrorMap error_map(const Image& test, const Image& reference, const ErrorMapOptions& options) {
  NR_CHECK_MSG(options.max_value >= 0.0 && std::isfinite(options.max_value),
               "error map max_value must be finite and >= 0, got {}", options.max_value);
  NR_CHECK_MSG(options.percentile > 0.0 && options.percentile <= 100.0,
               "error map percentile must be in (0, 100], got {}", options.percentile);
  const Image errors = pixel_errors(test, reference, options);

  // The scale: given, or a percentile of the finite errors.
  ErrorMap result;
  result.options = options;
  result.max_value = options.max_value;
  if (result.max_value == 0.0) {
    result.automatic = true;
    std::vector<float> finite;
    finite.reserve(errors.values().size());
    for (float v : errors.values())
      if (std::isfinite(v)) finite.push_back(v);
    double top = finite.empty() ? 0.0 : percentile(finite, options.percentile);
    // Mostly-zero errors give a zero percentile: fall back to the largest error so that the
    // few wrong pixels still show, then to 1 so that e / max is defined (all pixels are 0).
    if (!(top > 0.0) && !finite.empty()) top = *std::max_element(finite.begin(), finite.end());
    result.max_value = top > 0.0 ? top : 1.0;
  }

  // The colours.
  result.image = Image(errors.width(), errors.height(), 3);
  const double inv_max = 1.0 / result.max_value;
  for (int y = 0; y < errors.height(); ++y)
    for (int x = 0; x < errors.width(); ++x) {
      float e = errors.at(x, y, 0);
      // Non-finite errors (a NaN pixel, an Inf firefly) show the top colour.
      float t = std::isfinite(e) ? static_cast<float>(e * inv_max) : 1.f;
      result.image.set_rgb(x, y, color_map_linear(options.map, t));
    }
  return result;
}

Image color_bar(ColorMap map, int width, int height) {
  NR_CHECK(width, >=, 2);
  NR_CHECK(height, >=, 1);
  Image bar(width, height, 3);
  for (int x = 0; x < width; ++x) {
    Rgb c = color_map_linear(map, static_cast<float>(x) / static_cast<float>(width - 1));
    for (int y = 0; y < height; ++y) bar.set_rgb(x, y, c);
  }
  return bar;
}

}  // namespace nrlab
