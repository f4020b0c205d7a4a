#include "datasets/eval/view_evaluation.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/base/check.h"
#include "core/base/fs.h"
#include "core/base/json.h"
#include "core/base/stats.h"
#include "core/image/error_map.h"
#include "core/image/image_io.h"
#include "core/image/metrics.h"

namespace nrlab::datasets {

namespace fs = std::filesystem;

namespace {

constexpr int kSsimWindow = 11;

/// Display values are written as they are (they are sRGB-encoded already).
WriteOptions raw_png() {
  WriteOptions raw;
  raw.ldr_encoding = LdrEncoding::Raw;
  return raw;
}

/// Depth as a picture: magma from the nearest (bright) to the farthest (dark) surface seen,
/// faded by the opacity (empty pixels black).
Image depth_picture(const Image& depth, const Image& opacity) {
  float lo = std::numeric_limits<float>::infinity(), hi = -lo;
  for (size_t i = 0; i < depth.pixel_count(); ++i)
    if (opacity.data()[i] > 0.5f) {
      lo = std::min(lo, depth.data()[i]);
      hi = std::max(hi, depth.data()[i]);
    }
  Image pic(depth.width(), depth.height(), 3);
  for (size_t i = 0; i < depth.pixel_count(); ++i) {
    const float t = hi > lo ? (depth.data()[i] - lo) / (hi - lo) : 0.f;
    const Rgb c = color_map_linear(ColorMap::Magma, 1.f - t);
    const float a = std::clamp(opacity.data()[i], 0.f, 1.f);
    for (int ch = 0; ch < 3; ++ch) pic.data()[3 * i + ch] = c[ch] * a;
  }
  return pic;
}

}  // namespace

ImageScores score_display_images(const Image& prediction, const Image& reference) {
  ImageScores s;
  s.psnr = psnr(prediction, reference, 1.0);
  s.ssim = reference.width() >= kSsimWindow && reference.height() >= kSsimWindow
               ? ssim(prediction, reference)
               : std::numeric_limits<double>::quiet_NaN();
  s.mse = mse(prediction, reference);
  return s;
}

NamedFiles write_comparison(const fs::path& out_dir, const Image& prediction, const Image& reference) {
  write_image(out_dir / "reconstruction.png", prediction, raw_png());
  write_image(out_dir / "reference.png", reference, raw_png());
  write_image(out_dir / "error_map.png", error_map(prediction, reference).image);
  return {{"reconstruction", "reconstruction.png"}, {"reference", "reference.png"},
          {"error_map", "error_map.png"}};
}

ViewEvaluation evaluate_views(const MultiViewSplit& split, int max_views, const RenderViewFn& render,
                              const fs::path& out_dir) {
  NR_CHECK_MSG(!split.frames.empty(), "evaluate_views: the split '{}' has no views", split.split);
  const size_t views = max_views > 0 ? std::min<size_t>(split.frames.size(), static_cast<size_t>(max_views))
                                     : split.frames.size();
  ViewEvaluation out;
  double psnr_sum = 0, ssim_sum = 0, render_seconds = 0;
  int n_ssim = 0;
  Json per_view = Json::array();
  const fs::path dir = out_dir / "views";
  if (!out_dir.empty()) fs::create_directories(dir);
  for (size_t v = 0; v < views; ++v) {
    const DatasetFrame& f = split.frames[v];
    // 1. The method renders the view; the protocol times it.
    Stopwatch watch;
    const RenderedView r = render(f);
    const double seconds = watch.seconds();
    render_seconds += seconds;
    NR_CHECK_MSG(r.color.width() == f.rgb.width() && r.color.height() == f.rgb.height() &&
                     r.color.channels() == 3,
                 "the method rendered a {}x{}x{} image for a {}x{} view", r.color.width(),
                 r.color.height(), r.color.channels(), f.rgb.width(), f.rgb.height());
    // 2. Its scores against the view's image (both over the split's background).
    const ImageScores s = score_display_images(r.color, f.rgb);
    psnr_sum += s.psnr;
    if (std::isfinite(s.ssim)) {
      ssim_sum += s.ssim;
      ++n_ssim;
    }
    Json line = Json::object();
    line.set("view", static_cast<int64_t>(v));
    line.set("image", f.image_path.filename().string());
    line.set("psnr", s.psnr);
    line.set("ssim", s.ssim);
    line.set("seconds", seconds);
    per_view.push_back(line);
    if (out_dir.empty()) continue;
    // 3. Its images: prediction, error map, depth (linear EXR, and a picture).
    const std::string name = f.image_path.stem().string();
    write_image(dir / (name + ".png"), r.color, raw_png());
    write_image(dir / (name + "_error.png"), error_map(r.color, f.rgb).image);
    const bool has_depth = !r.depth.empty();
    if (has_depth) {
      write_image(dir / (name + "_depth.exr"), r.depth);
      write_image(dir / (name + "_depth.png"),
                  depth_picture(r.depth, r.opacity.empty() ? Image(r.depth.width(), r.depth.height(), 1, 1.f)
                                                           : r.opacity));
    }
    if (v == 0) {
      out.files = write_comparison(out_dir, r.color, f.rgb);
      if (has_depth) {
        write_image(out_dir / "depth.exr", r.depth);
        out.files.emplace_back("depth", "depth.exr");
      }
    }
  }
  if (!out_dir.empty()) {
    Json views_json = Json::object();
    views_json.set("split", split.split);
    Json bg = Json::array();
    for (int c = 0; c < 3; ++c) bg.push_back(static_cast<double>(split.background[c]));
    views_json.set("background", bg);
    views_json.set("views", per_view);
    write_file_atomic(dir / "views.json", views_json.dump(2) + "\n");
    out.files.emplace_back("views", "views/views.json");
  }
  const double n = static_cast<double>(views);
  out.metrics.emplace_back("psnr", psnr_sum / n);
  if (n_ssim > 0) out.metrics.emplace_back("ssim", ssim_sum / n_ssim);
  out.metrics.emplace_back("views", n);
  out.metrics.emplace_back("seconds_per_view", render_seconds / n);
  return out;
}

}  // namespace nrlab::datasets
