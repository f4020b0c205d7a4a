// False-colour error maps: a per-pixel error of a test image against a reference, mapped
// through a perceptually uniform colour map (viridis or magma) from 0 to a maximum that is
// given or chosen automatically (a percentile of the errors), plus a colour bar to print next
// to it. Outputs are linear RGB Images: write them with write_image's default options, which
// sRGB-encode them back to the colour map's published colours.
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include "core/image/image.h"
#include "core/image/metrics.h"
#include "core/math/vector.h"

namespace nrlab {

/// Perceptually uniform colour maps of matplotlib (van der Walt and Smith, 2015).
enum class ColorMap { Viridis, Magma };

/// "viridis" or "magma".
std::string_view to_string(ColorMap map);
/// Every colour map name, in declaration order.
const std::vector<std::string>& color_map_names();
/// The colour map called `name` (one of color_map_names()); InternalError otherwise.
ColorMap color_map_from_name(std::string_view name);

/// The colour map at t in [0, 1] (clamped; NaN maps to 1) as sRGB-encoded values, the form in
/// which the map is published. Interpolated linearly, in the encoded space, between 33 samples.
Rgb color_map_srgb(ColorMap map, float t);
/// color_map_srgb() decoded to linear RGB.
Rgb color_map_linear(ColorMap map, float t);

/// How the channel errors of one pixel become one number.
enum class ErrorReduce {
  Luminance,   ///< Rec.709 luminance weights of the RGB errors (1 channel: the value;
               ///< 2 channels: their mean)
  MaxChannel,  ///< the largest colour-channel error
};
/// "luminance" or "max".
std::string_view to_string(ErrorReduce reduce);

/// Options of error_map().
struct ErrorMapOptions {
  ErrorKind kind = ErrorKind::Absolute;         ///< per-channel error, see error_image()
  ErrorReduce reduce = ErrorReduce::Luminance;  ///< channel errors to one value per pixel
  ColorMap map = ColorMap::Viridis;             ///< colours from 0 to max_value
  /// The error shown at the top of the colour map; 0 means automatic: the `percentile`-th
  /// percentile of the finite pixel errors (so a few fireflies do not wash out the map).
  double max_value = 0.0;
  double percentile = 99.0;     ///< in (0, 100], for the automatic maximum
  double eps = kRelMseEpsilon;  ///< for ErrorKind::Relative

  std::string to_string() const;
};

/// A false-colour error map and the scale it used.
struct ErrorMap {
  Image image;             ///< linear RGB, same size as the inputs
  double max_value = 0;    ///< the error mapped to the top of the colour map (0 maps to the bottom)
  bool automatic = false;  ///< max_value came from the percentile
  ErrorMapOptions options;  ///< what was computed

  /// Describes the scale: "absolute error (luminance), viridis, 0 .. 0.0123 (99th percentile)".
  std::string to_string() const;
};

/// Per-pixel errors of `test` against `reference` (same size and channels, InputError
/// otherwise) reduced to one value per pixel over the first min(channels, 3) channels (a fourth,
/// alpha, is ignored). Non-finite errors are kept (NaN wins over Inf).
Image pixel_errors(const Image& test, const Image& reference, const ErrorMapOptions& options);

/// The error map of `test` against `reference`: each pixel's reduced error e is shown as
/// colour_map(e / max_value), clamped at the top; NaN and Inf errors show the top colour.
/// An automatic maximum of 0 (e.g. identical images) falls back to the largest error, then 1.
ErrorMap error_map(const Image& test, const Image& reference, const ErrorMapOptions& options = {});

/// A horizontal colour bar, `width` x `height` linear RGB: column x shows t = x / (width - 1),
/// so the left edge is 0 and the right edge is the map's max_value.
Image color_bar(ColorMap map, int width = 256, int height = 16);

}  // namespace nrlab
