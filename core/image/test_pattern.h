// Procedural test images with known content at every scale, for image-fitting experiments and
// tests that need a picture without shipping one ("builtin:NAME" wherever an image is read).
#pragma once

#include <string>
#include <vector>

#include "core/image/image.h"

namespace nrlab {

/// Names of the built-in patterns:
///  - "detail": a colour fractal (12 octaves of value noise), a zone plate, a Siemens star and
///    one-pixel grid lines in four quadrants: fine detail up to the pixel frequency.
///  - "zoneplate": 0.5 + 0.5 cos(2 pi w r^2) (r in image widths): every spatial frequency up
///    to Nyquist at r = 1/2, flat grey beyond (where it would alias).
///  - "checker": an 8x8 colour checkerboard (sharp edges, flat regions).
const std::vector<std::string>& test_pattern_names();

/// The pattern `name` at width x height (RGB, values in [0, 1], display-encoded). Deterministic.
/// ConfigError-free: an unknown name throws InputError listing the known ones.
Image make_test_pattern(const std::string& name, int width, int height);

}  // namespace nrlab
