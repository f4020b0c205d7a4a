// Procedural textures rasterized into images, so that every texture (file or procedural) takes
// the same lookup path. Used by scene files and by the built-in benchmark scene, whose textures
// must span low to high spatial frequencies.
#pragma once

#include <cstdint>
#include <string>

#include "core/image/image.h"

namespace nrlab {

struct ProceduralTexture {
  enum class Kind { Checker, Stripes, Grid, Noise, Gradient };
  Kind kind = Kind::Checker;
  Vec2i resolution{256, 256};
  float frequency =
      8.f;  ///< cells (checker, grid), periods (stripes) or base octave (noise) per unit UV
  Rgb color_a{0.1f}, color_b{0.9f};  ///< linear colours
  float line_width = 0.05f;          ///< grid: line width as a fraction of a cell
  int octaves = 4;                   ///< noise: fBm octaves
  uint64_t seed = 0;                 ///< noise
  float angle_deg = 0.f;             ///< stripes: orientation

  /// Rasterizes the texture with 4x4 supersampling per texel (box filtered, so high
  /// frequencies alias less). Values are linear RGB.
  Image rasterize() const;
  static Kind parse_kind(const std::string& name);  ///< "checker", ...; InputError otherwise
  std::string kind_name() const;
};

}  // namespace nrlab
