// Image error metrics. Every metric compares a test image with a reference of the same size and
// channel count (InputError otherwise) over all channels, alpha included: composite or drop
// alpha first. Sums run in double. A NaN or Inf in either image makes the result NaN or Inf:
// metrics never hide a broken render.
//
// Colour space: mse/rmse/relmse/psnr/ssim are computed on whatever values are passed (linear
// radiance from a renderer, or encoded values). The evaluation protocol's PSNR and SSIM are
// psnr_srgb() and ssim_srgb(): both images are clamped to [0, 1] and sRGB-encoded first
// (to_display with exposure 0 and the clamp operator, NaN as 0; no 8-bit quantization), i.e.
// the metric sees what a display shows.
#pragma once

#include <string>

#include "core/base/json.h"
#include "core/image/image.h"

namespace nrlab {

/// The eps of relmse(): keeps the relative error of near-black reference pixels finite (1e-2,
/// the value commonly used with relMSE in the Monte Carlo denoising literature).
inline constexpr double kRelMseEpsilon = 1e-2;

/// Mean over all values of (a - b)^2.
double mse(const Image& a, const Image& b);
/// sqrt(mse(a, b)).
double rmse(const Image& a, const Image& b);
/// Relative MSE: mean over all values of (x - y)^2 / (y^2 + eps), y from the reference.
/// eps = kRelMseEpsilon = 1e-2 by default. Not symmetric.
double relmse(const Image& test, const Image& reference, double eps = kRelMseEpsilon);
/// 10 log10(peak^2 / mse(a, b)) in dB on the values as passed (no encoding is applied);
/// +Inf for identical images.
double psnr(const Image& a, const Image& b, double peak = 1.0);

/// Parameters of ssim(); the defaults are Wang et al. 2004 and their ssim_index.m.
struct SsimOptions {
  int window = 11;             ///< side of the square Gaussian window, in pixels
  double sigma = 1.5;          ///< standard deviation of the (normalized) Gaussian window
  double k1 = 0.01;            ///< C1 = (k1 L)^2
  double k2 = 0.03;            ///< C2 = (k2 L)^2
  double dynamic_range = 1.0;  ///< L: 1 for values in [0, 1]

  std::string to_string() const;
};

/// SSIM with its per-window map.
struct SsimResult {
  double mean = 0.0;  ///< mean over windows and channels
  /// SSIM of each window, (width - window + 1) x (height - window + 1), one channel per input
  /// channel; pixel (x, y) is the window whose top-left corner is (x, y).
  Image map;
};

/// Structural similarity exactly as Wang et al. 2004, "Image quality assessment: from error
/// visibility to structural similarity" (their ssim_index.m): per channel, local means,
/// variances and covariance under an 11x11 Gaussian window (sigma 1.5, normalized to sum 1)
/// at every position fully inside the image (MATLAB filter2 'valid'; no padding, no
/// downsampling), SSIM = (2 mu_a mu_b + C1)(2 sigma_ab + C2) /
/// ((mu_a^2 + mu_b^2 + C1)(sigma_a^2 + sigma_b^2 + C2)), averaged over windows and channels.
/// InputError when the image is smaller than the window. Symmetric; 1 for identical images.
SsimResult ssim_map(const Image& a, const Image& b, const SsimOptions& options = {});
/// ssim_map(a, b, options).mean.
double ssim(const Image& a, const Image& b, const SsimOptions& options = {});

/// The evaluation protocol's PSNR: psnr() with peak 1 of both linear images clamped to [0, 1]
/// and sRGB-encoded.
double psnr_srgb(const Image& test_linear, const Image& reference_linear);
/// The evaluation protocol's SSIM: ssim() (defaults, L = 1) of both linear images clamped to
/// [0, 1] and sRGB-encoded.
double ssim_srgb(const Image& test_linear, const Image& reference_linear);

/// What a per-pixel error image holds, per channel (y from the reference).
enum class ErrorKind {
  Absolute,  ///< |x - y|
  Squared,   ///< (x - y)^2; its mean over all values is mse()
  Relative,  ///< (x - y)^2 / (y^2 + eps); its mean over all values is relmse()
};
/// "absolute", "squared", "relative".
std::string_view to_string(ErrorKind kind);

/// Per-pixel, per-channel error of `test` against `reference` (same size and channels).
Image error_image(const Image& test, const Image& reference, ErrorKind kind,
                  double eps = kRelMseEpsilon);

/// The metrics every run reports for one image pair.
struct ImageMetrics {
  double mse = 0.0;     ///< on the values as passed (linear radiance)
  double rmse = 0.0;    ///< on the values as passed
  double relmse = 0.0;  ///< on the values as passed, with relmse_eps
  double relmse_eps = kRelMseEpsilon;
  double psnr_srgb = 0.0;  ///< protocol PSNR, dB (clamped sRGB)
  double ssim_srgb = 0.0;  ///< protocol SSIM (clamped sRGB); NaN below 11x11 pixels

  /// One line, e.g. "PSNR(sRGB) 31.20 dB, SSIM(sRGB) 0.9412, MSE 1.2e-03, relMSE(eps=0.01) ...".
  std::string to_string() const;
  /// {"mse", "rmse", "relmse", "relmse_eps", "psnr_srgb", "ssim_srgb"}; the infinite PSNR of
  /// identical images is written as null (JSON has no Inf).
  Json to_json() const;
};

/// All of ImageMetrics for a linear test image against a linear reference.
ImageMetrics compute_metrics(const Image& test_linear, const Image& reference_linear,
                             double relmse_eps = kRelMseEpsilon);

}  // namespace nrlab
