// The images of reports: a run's reference and result, written as reference | result | error
// map with enlarged crops of the regions of largest error.
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "core/base/json.h"
#include "core/image/image.h"

namespace nrlab::report {

/// The w x h window of `img` at (x0, y0), each pixel repeated `scale` times in both directions
/// (coordinates past the border repeat the last row or column).
Image crop(const Image& img, int x0, int y0, int w, int h, int scale);

/// The top-left corners of the `count` windows of size w x h with the largest summed error in
/// channel 0 of `err`, not overlapping, largest first (non-finite errors count as large).
std::vector<std::pair<int, int>> worst_windows(const Image& err, int w, int h, int count);

/// Writes reference | result | error map (and crops of the two worst regions) as PNGs named
/// STEM_*.png in `dir`; returns the HTML of the panel (images referenced as images/FILE).
std::string image_panel(const Image& reference, const Image& result,
                        const std::filesystem::path& dir, const std::string& stem,
                        const std::string& caption);

/// The reference and result of a run folder, if it has image outputs: a render with
/// metrics.reference, or a training run with reference.png and reconstruction.png.
std::optional<std::pair<Image, Image>> run_images(const std::filesystem::path& run,
                                                  const Json& summary);

}  // namespace nrlab::report
