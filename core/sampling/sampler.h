// Samplers: the source of every random number a renderer draws (pbrt-v4's Sampler interface).
//
// A sampler hands out the dimensions of one pixel sample at a time. Every value is a
// deterministic function of (seed, pixel, sample index, dimension), never of the thread or of
// the order in which pixels are visited, so images are identical for any thread count. Each
// thread owns a clone().
//
// Dimensions: get_pixel_2d() always returns dimensions 0 and 1 (the film position), whatever
// has been drawn before; get_1d() and get_2d() take the following dimensions in order,
// starting at 2 (or at the `dimension` passed to start_pixel_sample(), if larger). A 2D draw
// uses two consecutive dimensions.
//
// Config keys (create_sampler):
//   type    string  one of sampler_registry().names()           (default "independent")
//   spp     int     samples per pixel, > 0                       (default 16)
//   seed    uint    decorrelates renders that share everything else (default 0)
//   jitter  bool    stratified only: random offset inside each stratum (default true)
#pragma once

#include <cstdint>
#include <memory>
#include <string>

#include "core/base/registry.h"
#include "core/math/vector.h"

namespace nrlab {

class Config;

class Sampler {
 public:
  virtual ~Sampler() = default;

  /// Samples per pixel this sampler was configured for; sample indices are in [0, spp).
  virtual int samples_per_pixel() const = 0;

  /// Starts sample `sample_index` of `pixel`; every later draw is a deterministic function of
  /// (seed, pixel, sample_index, dimension), never of the thread or call order across pixels.
  /// get_1d()/get_2d() continue at max(dimension, 2).
  virtual void start_pixel_sample(Vec2i pixel, int sample_index, int dimension = 0) = 0;

  /// The next dimension, in [0, 1).
  virtual float get_1d() = 0;
  /// The next two dimensions, each in [0, 1).
  virtual Vec2f get_2d() = 0;
  /// The film position inside the pixel, in [0, 1)^2: dimensions 0 and 1 of the sample. Does
  /// not move the dimension counter, so calling it twice gives the same point.
  virtual Vec2f get_pixel_2d() = 0;

  /// An independent copy with the same configuration (one per thread).
  virtual std::unique_ptr<Sampler> clone() const = 0;
  /// One line naming the type and its parameters.
  virtual std::string to_string() const = 0;
};

/// Parameters every sampler reads.
struct SamplerConfig {
  int spp = 16;       ///< samples per pixel, > 0
  uint64_t seed = 0;  ///< global seed mixed into every stream and scramble

  /// Reads `spp` and `seed`; a non-positive spp is a ConfigError at the key.
  static SamplerConfig from_config(const Config& cfg);
};

using SamplerRegistry = Registry<std::unique_ptr<Sampler>(const Config&)>;

/// The sampler family's registry, filled by the registration step (register_core()).
SamplerRegistry& sampler_registry();
/// Adds independent, stratified, halton and sobol to `registry`.
void register_builtin_samplers(SamplerRegistry& registry);

/// The sampler named by `type` (default "independent") configured from `cfg`. An unknown type
/// is a ConfigError that lists the known ones.
std::unique_ptr<Sampler> create_sampler(const Config& cfg);

}  // namespace nrlab
