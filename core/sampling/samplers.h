// The built-in samplers. Create them through create_sampler(); the classes are public so that
// code which needs one particular sampler (a test, a light-baking pass) can build it directly.
#pragma once

#include "core/sampling/pcg32.h"
#include "core/sampling/sampler.h"

namespace nrlab {

/// Uniform random numbers, pbrt-v4 style: PCG32 stream hash(pixel, seed), advanced to
/// sample_index * 65536 + dimension, so each pixel sample owns 65536 dimensions.
class IndependentSampler final : public Sampler {
 public:
  explicit IndependentSampler(SamplerConfig config);
  static std::unique_ptr<Sampler> from_config(const Config& cfg);

  int samples_per_pixel() const override { return m_config.spp; }
  void start_pixel_sample(Vec2i pixel, int sample_index, int dimension = 0) override;
  float get_1d() override;
  Vec2f get_2d() override;
  Vec2f get_pixel_2d() override;
  std::unique_ptr<Sampler> clone() const override;
  std::string to_string() const override;

 private:
  SamplerConfig m_config;
  Pcg32 m_pixel_rng;  ///< positioned at dimension 0 of the current sample
  Pcg32 m_rng;        ///< positioned at the next dimension
};

/// Jittered stratification: the spp samples of a pixel fall one per stratum of an x * y = spp
/// grid (x the largest divisor of spp not above sqrt(spp); a prime spp gives 1 x spp). Each
/// dimension (pair) assigns strata to sample indices by its own hash-seeded permutation, so
/// dimensions are decorrelated (Kensler 2013's padding). Offsets inside the strata come from
/// a PCG32 stream as in IndependentSampler, or are 0.5 with jitter off.
class StratifiedSampler final : public Sampler {
 public:
  StratifiedSampler(SamplerConfig config, bool jitter);
  static std::unique_ptr<Sampler> from_config(const Config& cfg);

  int samples_per_pixel() const override { return m_config.spp; }
  void start_pixel_sample(Vec2i pixel, int sample_index, int dimension = 0) override;
  float get_1d() override;
  Vec2f get_2d() override;
  Vec2f get_pixel_2d() override;
  std::unique_ptr<Sampler> clone() const override;
  std::string to_string() const override;

  /// The stratum grid: x_strata() * y_strata() == samples_per_pixel().
  int x_strata() const { return m_x_strata; }
  int y_strata() const { return m_y_strata; }

 private:
  /// The 2D stratified point for `dimension` (and dimension + 1), offsets from `rng`.
  Vec2f sample_2d(int dimension, Pcg32& rng) const;

  SamplerConfig m_config;
  bool m_jitter = true;
  int m_x_strata = 1, m_y_strata = 1;
  Vec2i m_pixel{0, 0};
  int m_sample_index = 0;
  int m_dimension = 2;
  Pcg32 m_pixel_rng, m_rng;
};

/// The Halton sequence per pixel: sample i of a pixel is point i of the Halton sequence,
/// dimension d in base prime(d) (cycling through kPrimeCount primes), Owen-scrambled with a
/// seed hash(pixel, d, seed). The pixel position uses bases 2 and 3.
class HaltonSampler final : public Sampler {
 public:
  explicit HaltonSampler(SamplerConfig config);
  static std::unique_ptr<Sampler> from_config(const Config& cfg);

  int samples_per_pixel() const override { return m_config.spp; }
  void start_pixel_sample(Vec2i pixel, int sample_index, int dimension = 0) override;
  float get_1d() override;
  Vec2f get_2d() override;
  Vec2f get_pixel_2d() override;
  std::unique_ptr<Sampler> clone() const override;
  std::string to_string() const override;

 private:
  float sample_dimension(int dimension) const;

  SamplerConfig m_config;
  Vec2i m_pixel{0, 0};
  int m_sample_index = 0;
  int m_dimension = 2;
};

/// Padded, Owen-scrambled Sobol (pbrt-v4's PaddedSobolSampler idea): every 2D draw is the
/// (0, 2)-sequence of Sobol dimensions 0 and 1, with the pixel's sample indices shuffled by a
/// permutation seeded by a hash of (pixel, seed, dimension) and each coordinate scrambled with
/// its own seed (a fast nested scramble); a 1D draw is the scrambled van der Corput sequence. With
/// a power-of-two spp the samples of every 2D draw form a (0, m, 2)-net; other counts take the
/// first spp points.
class SobolSampler final : public Sampler {
 public:
  explicit SobolSampler(SamplerConfig config);
  static std::unique_ptr<Sampler> from_config(const Config& cfg);

  int samples_per_pixel() const override { return m_config.spp; }
  void start_pixel_sample(Vec2i pixel, int sample_index, int dimension = 0) override;
  float get_1d() override;
  Vec2f get_2d() override;
  Vec2f get_pixel_2d() override;
  std::unique_ptr<Sampler> clone() const override;
  std::string to_string() const override;

 private:
  Vec2f sample_2d(int dimension) const;
  /// The sample index seen by the draw seeded `dimension_seed`: a seeded permutation of [0, spp).
  uint32_t shuffled_index(uint64_t dimension_seed) const;

  SamplerConfig m_config;
  int m_log2_spp = -1;        ///< log2(spp) when spp is a power of two, else -1
  uint64_t m_pixel_hash = 0;  ///< hash(pixel, seed), computed once per pixel sample
  int m_sample_index = 0;
  int m_dimension = 2;
};

}  // namespace nrlab
