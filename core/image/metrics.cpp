#include "core/image/metrics.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "core/base/check.h"
#include "core/base/error.h"
#include "core/base/format.h"
#include "core/base/parallel.h"
#include "core/image/tonemap.h"

namespace nrlab {

namespace {

/// InputError unless `a` and `b` are non-empty with the same size and channel count.
void require_same_shape(const Image& a, const Image& b, std::string_view metric) {
  if (a.width() != b.width() || a.height() != b.height())
    throw InputError(SourceLocation{}, format("{}: images differ in size: {}x{} vs {}x{}", metric,
                                              a.width(), a.height(), b.width(), b.height()));
  if (a.channels() != b.channels())
    throw InputError(SourceLocation{}, format("{}: images differ in channel count: {} vs {}",
                                              metric, a.channels(), b.channels()));
  if (a.empty()) throw InputError(SourceLocation{}, format("{}: images are empty", metric));
}

/// Sum over all values of f(x, y), in double, in storage order.
template <class F>
double sum_over(const Image& a, const Image& b, F f) {
  const std::vector<float>& x = a.values();
  const std::vector<float>& y = b.values();
  double sum = 0.0;
  for (size_t i = 0; i < x.size(); ++i)
    sum += f(static_cast<double>(x[i]), static_cast<double>(y[i]));
  return sum;
}

/// The protocol's display encoding: exposure 0, clamp to [0, 1], sRGB.
Image protocol_display(const Image& linear) {
  return to_display(linear, ToneMapOptions{0.f, ToneMapOperator::Clamp});
}

/// a^2 + b^2, exactly symmetric in a and b: GCC contracts a * a + b * b into fma(a, a, b * b)
/// by default in C++, which is not; with the operands sorted and an explicit fma it is.
double sum_of_squares(double a, double b) {
  if (a > b) std::swap(a, b);
  return std::fma(a, a, b * b);
}

/// Rows of SSIM windows computed together: each block re-filters window - 1 extra input rows,
/// so taller blocks waste less; 32 keeps a block's buffers small (5 x 42 rows x width doubles).
constexpr int kSsimBlockRows = 32;

}  // namespace

double mse(const Image& a, const Image& b) {
  require_same_shape(a, b, "mse");
  double sum = sum_over(a, b, [](double x, double y) { return (x - y) * (x - y); });
  return sum / static_cast<double>(a.values().size());
}

double rmse(const Image& a, const Image& b) {
  return std::sqrt(mse(a, b));
}

double relmse(const Image& test, const Image& reference, double eps) {
  require_same_shape(test, reference, "relmse");
  NR_CHECK(eps, >, 0.0);
  double sum = sum_over(test, reference,
                        [eps](double x, double y) { return (x - y) * (x - y) / (y * y + eps); });
  return sum / static_cast<double>(test.values().size());
}

double psnr(const Image& a, const Image& b, double peak) {
  NR_CHECK(peak, >, 0.0);
  double m = mse(a, b);
  if (m == 0.0) return std::numeric_limits<double>::infinity();
  return 10.0 * std::log10(peak * peak / m);
}

std::string SsimOptions::to_string() const {
  return format("SsimOptions(window={}, sigma={}, k1={}, k2={}, dynamic_range={})", window, sigma,
                k1, k2, dynamic_range);
}

SsimResult ssim_map(const Image& a, const Image& b, const SsimOptions& options) {
  require_same_shape(a, b, "ssim");
  NR_CHECK(options.window, >=, 1);
  NR_CHECK(options.sigma, >, 0.0);
  // Positive constants keep flat windows (zero variance and mean) away from 0 / 0.
  NR_CHECK(options.k1, >, 0.0);
  NR_CHECK(options.k2, >, 0.0);
  NR_CHECK(options.dynamic_range, >, 0.0);
  const int win = options.window;
  const int width = a.width(), height = a.height(), channels = a.channels();
  if (width < win || height < win)
    throw InputError(SourceLocation{}, format("ssim: image {}x{} is smaller than the {}x{} window",
                                              width, height, win, win));

  // The normalized 2-D Gaussian is the outer product of the normalized 1-D one, so filtering
  // separably (rows, then columns) gives the same weights as Wang's 2-D window.
  std::vector<double> g(static_cast<size_t>(win));
  const double centre = 0.5 * (win - 1);
  double g_sum = 0.0;
  for (int i = 0; i < win; ++i) {
    double d = i - centre;
    g[static_cast<size_t>(i)] = std::exp(-d * d / (2.0 * options.sigma * options.sigma));
    g_sum += g[static_cast<size_t>(i)];
  }
  for (double& w : g) w /= g_sum;

  const double c1 = (options.k1 * options.dynamic_range) * (options.k1 * options.dynamic_range);
  const double c2 = (options.k2 * options.dynamic_range) * (options.k2 * options.dynamic_range);
  const int out_w = width - win + 1, out_h = height - win + 1;
  const size_t ow = static_cast<size_t>(out_w);
  std::vector<double> values(ow * static_cast<size_t>(out_h) * static_cast<size_t>(channels));
  const float* pa = a.data();
  const float* pb = b.data();
  auto at = [&](const float* p, int x, int y, int c) {
    return static_cast<double>(
        p[(static_cast<size_t>(y) * static_cast<size_t>(width) + static_cast<size_t>(x)) *
              static_cast<size_t>(channels) +
          static_cast<size_t>(c)]);
  };

  const int n_blocks = (out_h + kSsimBlockRows - 1) / kSsimBlockRows;
  parallel_for(n_blocks, 1, [&](int64_t begin, int64_t end, int) {
    for (int64_t block = begin; block < end; ++block) {
      const int y0 = static_cast<int>(block) * kSsimBlockRows;
      const int y1 = std::min(out_h, y0 + kSsimBlockRows);
      const int rows = y1 - y0 + win - 1;
      // Horizontally filtered moments of input rows y0 .. y1 + win - 2: E[a], E[b], E[a^2],
      // E[b^2], E[ab], each rows x out_w.
      const size_t plane = static_cast<size_t>(rows) * ow;
      std::vector<double> h(5 * plane);
      for (int c = 0; c < channels; ++c) {
        // Step 1: filter along rows.
        for (int r = 0; r < rows; ++r) {
          const int y = y0 + r;
          for (int x = 0; x < out_w; ++x) {
            double m[5] = {0, 0, 0, 0, 0};
            for (int k = 0; k < win; ++k) {
              double w = g[static_cast<size_t>(k)];
              double va = at(pa, x + k, y, c), vb = at(pb, x + k, y, c);
              m[0] += w * va;
              m[1] += w * vb;
              // w * (va * vb), not (w * va) * vb: the same rounding for ssim(a, b) and
              // ssim(b, a), so SSIM is exactly symmetric.
              m[2] += w * (va * va);
              m[3] += w * (vb * vb);
              m[4] += w * (va * vb);
            }
            for (int q = 0; q < 5; ++q)
              h[static_cast<size_t>(q) * plane + static_cast<size_t>(r) * ow +
                static_cast<size_t>(x)] = m[q];
          }
        }
        // Step 2: filter along columns and evaluate SSIM for each window.
        for (int y = y0; y < y1; ++y) {
          for (int x = 0; x < out_w; ++x) {
            double m[5] = {0, 0, 0, 0, 0};
            for (int k = 0; k < win; ++k) {
              double w = g[static_cast<size_t>(k)];
              size_t idx = static_cast<size_t>(y - y0 + k) * ow + static_cast<size_t>(x);
              for (int q = 0; q < 5; ++q) m[q] += w * h[static_cast<size_t>(q) * plane + idx];
            }
            // Explicit fma: the compiler may contract a * b - c on one operand and not on the
            // other, which would break the exact symmetry ssim(a, b) == ssim(b, a).
            const double mu_a = m[0], mu_b = m[1];
            const double var_a = std::fma(-mu_a, mu_a, m[2]);
            const double var_b = std::fma(-mu_b, mu_b, m[3]);
            const double cov = std::fma(-mu_a, mu_b, m[4]);
            const double s = (std::fma(2.0 * mu_a, mu_b, c1) * (2.0 * cov + c2)) /
                             ((sum_of_squares(mu_a, mu_b) + c1) * (var_a + var_b + c2));
            values[(static_cast<size_t>(y) * ow + static_cast<size_t>(x)) *
                       static_cast<size_t>(channels) +
                   static_cast<size_t>(c)] = s;
          }
        }
      }
    }
  });

  // Mean in storage order (independent of the thread schedule) and the float map.
  SsimResult result;
  result.map = Image(out_w, out_h, channels);
  double sum = 0.0;
  for (size_t i = 0; i < values.size(); ++i) {
    sum += values[i];
    result.map.values()[i] = static_cast<float>(values[i]);
  }
  result.mean = sum / static_cast<double>(values.size());
  return result;
}

double ssim(const Image& a, const Image& b, const SsimOptions& options) {
  return ssim_map(a, b, options).mean;
}

double psnr_srgb(const Image& test_linear, const Image& reference_linear) {
  require_same_shape(test_linear, reference_linear, "psnr_srgb");
  return psnr(protocol_display(test_linear), protocol_display(reference_linear), 1.0);
}

double ssim_srgb(const Image& test_linear, const Image& reference_linear) {
  require_same_shape(test_linear, reference_linear, "ssim_srgb");
  return ssim(protocol_display(test_linear), protocol_display(reference_linear));
}

std::string_view to_string(ErrorKind kind) {
  switch (kind) {
    case ErrorKind::Absolute:
      return "absolute";
    case ErrorKind::Squared:
      return "squared";
    case ErrorKind::Relative:
      return "relative";
  }
  return "?";
}

Image error_image(const Image& test, const Image& reference, ErrorKind kind, double eps) {
  require_same_shape(test, reference, "error_image");
  NR_CHECK(eps, >, 0.0);
  Image out(test.width(), test.height(), test.channels());
  const std::vector<float>& x = test.values();
  const std::vector<float>& y = reference.values();
  std::vector<float>& e = out.values();
  for (size_t i = 0; i < x.size(); ++i) {
    double d = static_cast<double>(x[i]) - static_cast<double>(y[i]);
    double yy = static_cast<double>(y[i]);
    double v = kind == ErrorKind::Absolute  ? std::abs(d)
               : kind == ErrorKind::Squared ? d * d
                                            : d * d / (yy * yy + eps);
    e[i] = static_cast<float>(v);
  }
  return out;
}

std::string ImageMetrics::to_string() const {
  return format(
      "PSNR(sRGB) {:.2f} dB, SSIM(sRGB) {:.4f}, MSE {:.4e}, RMSE {:.4e}, relMSE(eps={}) {:.4e}",
      psnr_srgb, ssim_srgb, mse, rmse, relmse_eps, relmse);
}

Json ImageMetrics::to_json() const {
  Json j = Json::object();
  j.set("mse", mse);
  j.set("rmse", rmse);
  j.set("relmse", relmse);
  j.set("relmse_eps", relmse_eps);
  j.set("psnr_srgb", psnr_srgb);
  j.set("ssim_srgb", ssim_srgb);
  return j;
}

ImageMetrics compute_metrics(const Image& test_linear, const Image& reference_linear,
                             double relmse_eps) {
  require_same_shape(test_linear, reference_linear, "compute_metrics");
  ImageMetrics m;
  m.mse = mse(test_linear, reference_linear);
  m.rmse = std::sqrt(m.mse);
  m.relmse = relmse(test_linear, reference_linear, relmse_eps);
  m.relmse_eps = relmse_eps;
  const Image test_display = protocol_display(test_linear);
  const Image reference_display = protocol_display(reference_linear);
  m.psnr_srgb = psnr(test_display, reference_display, 1.0);
  // SSIM needs at least one full window; tiny images (thumbnails, tests) report NaN for it.
  const int window = SsimOptions{}.window;
  m.ssim_srgb = test_linear.width() >= window && test_linear.height() >= window
                    ? ssim(test_display, reference_display)
                    : std::numeric_limits<double>::quiet_NaN();
  return m;
}

}  // namespace nrlab
