// Tone mapping: linear HDR radiance to displayable values.
//
//   linear value --(x 2^exposure)--> operator --> display-referred linear [0, 1]   tonemap()
//                                                 --(sRGB encode)--> [0, 1]        to_display()
//
// tonemap() returns linear values: write them with write_image's default (sRGB-encoding)
// options. to_display() returns sRGB-encoded values: write them with LdrEncoding::Raw, or the
// encoding is applied twice.
//
// Channels: with 3 or 4 channels the first three are RGB; with 1 or 2 every colour channel is
// mapped on its own (grey). A fourth channel is alpha: never exposed or mapped, only clamped to
// [0, 1]. Inputs are sanitized first: NaN and negative values become 0 (a display cannot show
// them, and a NaN must not spread through the luminance to its neighbouring channels); +Inf
// saturates to white. All arithmetic is in double, so no finite input overflows.
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include "core/config/config.h"
#include "core/image/image.h"
#include "core/math/vector.h"

namespace nrlab {

/// The curve applied after exposure.
enum class ToneMapOperator {
  /// min(x, 1): the identity on [0, 1]. With exposure 0 this is the evaluation protocol's
  /// display transform (metrics are computed on clamped sRGB values).
  Clamp,
  /// Reinhard et al. 2002, luminance-preserving: rgb / (1 + L) with L the Rec.709 luminance,
  /// so hue and saturation are kept and L maps to L / (1 + L); a saturated channel may exceed 1
  /// and is clamped afterwards.
  Reinhard,
  /// Reinhard per channel: x / (1 + x) on each of R, G, B (desaturates bright colours).
  ReinhardRgb,
  /// The fitted ACES filmic curve of K. Narkowicz ("ACES Filmic Tone Mapping Curve", 2016):
  /// x (2.51 x + 0.03) / (x (2.43 x + 0.59) + 0.14) per channel, clamped to [0, 1]. The fit is
  /// pre-exposed (1 maps to about 0.8); the original ACES RRT+ODT corresponds to exposure
  /// log2(0.6) = -0.74 stops.
  Aces,
};

/// "clamp", "reinhard", "reinhard_rgb", "aces".
std::string_view to_string(ToneMapOperator op);
/// Every operator name, in declaration order (for config choices and tests).
const std::vector<std::string>& tonemap_operator_names();
/// The operator called `name` (one of tonemap_operator_names()); InternalError otherwise.
ToneMapOperator tonemap_operator_from_name(std::string_view name);

/// How HDR values become display values.
struct ToneMapOptions {
  /// Exposure in stops: values are multiplied by 2^exposure before the operator.
  float exposure = 0.f;
  /// The curve after exposure.
  ToneMapOperator op = ToneMapOperator::Clamp;

  /// Reads `exposure` (float, default 0, finite, |exposure| <= 64) and `tonemap` (one of
  /// tonemap_operator_names(), default "clamp"); ConfigError at the offending key otherwise.
  static ToneMapOptions from_config(const Config& cfg);
  std::string to_string() const;
};

/// 2^ev, the factor that an exposure of `ev` stops applies.
double exposure_scale(float ev);

/// The operator's curve on one already exposed, sanitized, non-negative value (per-channel
/// operators; Reinhard maps the luminance this way). Result in [0, 1].
double tonemap_curve(ToneMapOperator op, double x);

/// One linear RGB value through exposure and operator: display-referred linear in [0, 1].
Rgb tonemap(const Rgb& linear, const ToneMapOptions& options);

/// A linear image through exposure and operator: display-referred linear values in [0, 1],
/// same size and channels. Write it with the default (sRGB-encoding) write options.
Image tonemap(const Image& linear, const ToneMapOptions& options);

/// A linear image through exposure, operator and the sRGB encoding: display-encoded values in
/// [0, 1], same size and channels (alpha is not encoded). Write it with LdrEncoding::Raw.
Image to_display(const Image& linear, const ToneMapOptions& options = {});

}  // namespace nrlab
