// The evaluation protocol of docs/evaluation.md, written once for every image method (NeRF,
// Gaussian splatting, image fitting): a method renders, this scores and writes. Metrics are
// PSNR (peak 1), SSIM (11x11 Gaussian window; none below that size) and MSE of display images
// (sRGB-encoded values in [0, 1]) against the views' images over the dataset's background.
#pragma once

#include <filesystem>
#include <functional>
#include <string>
#include <utility>
#include <vector>

#include "core/image/image.h"
#include "datasets/formats/blender_dataset.h"

namespace nrlab::datasets {

/// Named values in a stable order (metrics), and (kind, file relative to the output folder).
using NamedValues = std::vector<std::pair<std::string, double>>;
using NamedFiles = std::vector<std::pair<std::string, std::string>>;

/// The protocol's scores of one display image against its reference (same size, 3 channels).
struct ImageScores {
  double psnr = 0;
  double ssim = 0;  ///< NaN when the image is smaller than the 11x11 window
  double mse = 0;
};
ImageScores score_display_images(const Image& prediction, const Image& reference);

/// Writes reconstruction.png, reference.png and error_map.png (false-colour absolute error,
/// viridis) of display images into `out_dir`; returns them as files.
NamedFiles write_comparison(const std::filesystem::path& out_dir, const Image& prediction,
                            const Image& reference);

/// What a method renders for one evaluated view.
struct RenderedView {
  Image color;    ///< display values over the split's background, clamped to [0, 1], 3 channels
  Image depth;    ///< optional: distance along each pixel's ray to the expected surface
                  ///< (0 where nothing is hit), 1 channel
  Image opacity;  ///< with depth: accumulated opacity, 1 channel
};
using RenderViewFn = std::function<RenderedView(const DatasetFrame& frame)>;

struct ViewEvaluation {
  NamedValues metrics;  ///< psnr, ssim (when any view has one), views, seconds_per_view
  NamedFiles files;     ///< written files (with an output folder)
};

/// Renders the first `max_views` views of `split` (0: every view) with `render`, timing each,
/// scores each against its image and averages over views. With a non-empty `out_dir`, writes
/// for every view views/NAME.png (the prediction), NAME_error.png and, when the method gives
/// depth, NAME_depth.exr and NAME_depth.png; views/views.json (split, background, and per view
/// its image, PSNR, SSIM and seconds); and the first view as reconstruction.png, reference.png,
/// error_map.png (and depth.exr).
ViewEvaluation evaluate_views(const MultiViewSplit& split, int max_views,
                              const RenderViewFn& render, const std::filesystem::path& out_dir);

}  // namespace nrlab::datasets
