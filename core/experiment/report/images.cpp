#include "core/experiment/report/images.h"

#include <algorithm>
#include <cmath>

#include "core/base/format.h"
#include "core/base/log.h"
#include "core/experiment/report/page.h"
#include "core/experiment/report/stats.h"
#include "core/image/error_map.h"
#include "core/image/image_io.h"
#include "core/image/metrics.h"

namespace nrlab::report {

namespace fs = std::filesystem;

Image crop(const Image& img, int x0, int y0, int w, int h, int scale) {
  Image out(w * scale, h * scale, img.channels());
  for (int y = 0; y < h * scale; ++y)
    for (int x = 0; x < w * scale; ++x)
      for (int c = 0; c < img.channels(); ++c)
        out.at(x, y, c) = img.at(std::min(img.width() - 1, x0 + x / scale),
                                 std::min(img.height() - 1, y0 + y / scale), c);
  return out;
}

std::vector<std::pair<int, int>> worst_windows(const Image& err, int w, int h, int count) {
  const int W = err.width(), H = err.height();
  // Summed-area table of the error (non-finite errors count as large).
  std::vector<double> sat(static_cast<size_t>(W + 1) * static_cast<size_t>(H + 1), 0.0);
  auto at = [&](int x, int y) -> double& {
    return sat[static_cast<size_t>(y) * static_cast<size_t>(W + 1) + static_cast<size_t>(x)];
  };
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) {
      float e = err.at(x, y, 0);
      at(x + 1, y + 1) = (std::isfinite(e) ? e : 1e3) + at(x, y + 1) + at(x + 1, y) - at(x, y);
    }
  std::vector<std::pair<int, int>> picked;
  const int step = std::max(1, std::min(w, h) / 4);
  for (int k = 0; k < count; ++k) {
    double best = -1;
    std::pair<int, int> where{-1, -1};
    for (int y = 0; y + h <= H; y += step)
      for (int x = 0; x + w <= W; x += step) {
        bool overlaps = false;
        for (auto [px, py] : picked)
          overlaps = overlaps || (std::abs(px - x) < w && std::abs(py - y) < h);
        if (overlaps) continue;
        double s = at(x + w, y + h) - at(x, y + h) - at(x + w, y) + at(x, y);
        if (s > best) {
          best = s;
          where = {x, y};
        }
      }
    if (where.first < 0) break;
    picked.push_back(where);
  }
  return picked;
}

std::string image_panel(const Image& reference_in, const Image& result_in, const fs::path& dir,
                        const std::string& stem, const std::string& caption) {
  Image reference = reference_in.with_channels(3), result = result_in.with_channels(3);
  if (reference.width() != result.width() || reference.height() != result.height())
    return format("<p class=warn>{}: the result is {}x{}, the reference {}x{}</p>", esc(caption),
                  result.width(), result.height(), reference.width(), reference.height());
  fs::create_directories(dir);
  ErrorMapOptions eo;
  eo.kind = ErrorKind::Absolute;
  ErrorMap em = error_map(result, reference, eo);
  Image err = pixel_errors(result, reference, eo);
  write_image(dir / (stem + "_reference.png"), reference);
  write_image(dir / (stem + "_result.png"), result);
  write_image(dir / (stem + "_error.png"), em.image);
  const ImageMetrics m = compute_metrics(result, reference);
  std::string html = format(
      "<div class=panel><div class=caption>{}</div><div class=row>"
      "<figure><img src=\"images/{}_reference.png\" alt=\"reference\"><figcaption>reference"
      "</figcaption></figure>"
      "<figure><img src=\"images/{}_result.png\" alt=\"result\"><figcaption>result: PSNR(sRGB) "
      "{:.2f} dB, SSIM(sRGB) {:.4f}, RMSE {}</figcaption></figure>"
      "<figure><img src=\"images/{}_error.png\" alt=\"error map\"><figcaption>error map: {}"
      "</figcaption></figure></div>\n",
      esc(caption), stem, stem, m.psnr_srgb, m.ssim_srgb, num(m.rmse), stem, esc(em.to_string()));
  const int cw = std::max(8, std::min(reference.width(), reference.height()) / 6);
  const int scale = std::max(1, 192 / cw);
  int k = 0;
  for (auto [x, y] : worst_windows(err, cw, cw, 2)) {
    html += "<div class=row>";
    for (const auto& [img, what] : {std::pair<const Image*, const char*>{&reference, "reference"},
                                    {&result, "result"},
                                    {&em.image, "error"}}) {
      const std::string file = format("{}_crop{}_{}.png", stem, k, what);
      write_image(dir / file, crop(*img, x, y, cw, cw, scale));
      html += format(
          "<figure class=crop><img src=\"images/{}\" alt=\"crop\"><figcaption>{} at ({}, {}), "
          "{}x{} px, x{}</figcaption></figure>",
          file, what, x, y, cw, cw, scale);
    }
    html += "</div>\n";
    ++k;
  }
  return html + "</div>\n";
}

std::optional<std::pair<Image, Image>> run_images(const fs::path& run, const Json& summary) {
  try {
    if (fs::exists(run / "reference.png") && fs::exists(run / "reconstruction.png"))
      return std::pair{read_image(run / "reference.png"), read_image(run / "reconstruction.png")};
    if (const Json* m = summary.find("metrics"))
      if (const Json* ref = m->find("reference"); ref && fs::exists(run / "image.exr"))
        if (fs::exists(ref->as_string()))
          return std::pair{read_image(ref->as_string()), read_image(run / "image.exr")};
  } catch (const std::exception& e) {
    log_warn("report: cannot read the images of {}: {}", run.string(), e.what());
  }
  return std::nullopt;
}

}  // namespace nrlab::report
