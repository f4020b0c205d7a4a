// The built-in samplers. Create them through create_sampler(); the classes are public so that
// code which needs one particular sampler (a test, a light-baking pass) can build it directly.
#pragma once

#include "core/sampling/lowdiscrepancy.h"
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
  // The draws are inline so that callers holding a SobolSampler (the path tracer picks its
  // instance by sampler type) inline them; through Sampler& they stay virtual calls.
  float get_1d() override;
  Vec2f get_2d() override;
  Vec2f get_pixel_2d() override { return sample_2d(0); }
  std::unique_ptr<Sampler> clone() const override;
  std::string to_string() const override;

  /// Draws ahead without moving the dimension counter: what get_1d() / get_2d() would return
  /// at `dimension` (the wavefront path tracer draws a whole bounce for a batch of paths at
  /// once, independent chains the CPU overlaps, then skips the counter past them).
  float sample_1d_at(int dimension) const;
  Vec2f sample_2d_at(int dimension) const { return sample_2d(dimension); }
  int dimension() const { return m_dimension; }
  void skip_dimensions(int n) { m_dimension += n; }

 private:
  /// The seed of one dimension of one pixel sample: one mix of the pixel's hash.
  static uint64_t dimension_seed(uint64_t pixel_hash, int dimension) {
    return mix_bits(pixel_hash ^ (static_cast<uint64_t>(dimension) * 0x9e3779b97f4a7c15ull));
  }
  // The scrambler mixes its seed again, so the coordinates' seeds differ by constants.
  static constexpr uint64_t kSeedX = 0x5bd1e9955bd1e995ull, kSeedY = 0xc2b2ae3d27d4eb4full;

  Vec2f sample_2d(int dimension) const;
  /// The sample index seen by the draw seeded `dimension_seed`: a seeded permutation of [0, spp).
  uint32_t shuffled_index(uint64_t dimension_seed) const;

  SamplerConfig m_config;
  int m_log2_spp = -1;        ///< log2(spp) when spp is a power of two, else -1
  uint64_t m_pixel_hash = 0;  ///< hash(pixel, seed), computed once per pixel sample
  int m_sample_index = 0;
  /// With spp = 2^m (m > 0): reverse_bits(sample index << (32 - m)), the input of the index
  /// shuffle's scramble, which is the same for every dimension of the sample.
  uint32_t m_index_reversed = 0;
  int m_dimension = 2;
};

// Every value below equals pbrt-style sobol_sample(shuffled_index, dim, seed) on the
// nested-scrambled index, computed with the bit reversals that cancel removed: the index
// shuffle's scramble starts from the reversed index (kept per sample), dimension 0's bits are
// the reversed index, which the scrambler reverses back, and dimension 1's reversed bits come
// from a table (sobol_dim1_bits_reversed()).

inline uint32_t SobolSampler::shuffled_index(uint64_t dimension_seed) const {
  // With spp = 2^m, a nested scramble of the m-bit index is a permutation of [0, spp) at a
  // fraction of permutation_element's cost; any other spp takes the general permutation.
  if (m_log2_spp == 0) return 0;
  if (m_log2_spp > 0)
    return reverse_bits(
               fast_owen_scramble_reversed(m_index_reversed, fast_owen_key(dimension_seed))) >>
           (32 - m_log2_spp);
  return permutation_element(static_cast<uint32_t>(m_sample_index),
                             static_cast<uint32_t>(m_config.spp), dimension_seed);
}

inline float SobolSampler::sample_1d_at(int dimension) const {
  // Shuffle which of the first spp points this sample gets, then scramble the point.
  const uint64_t h = dimension_seed(m_pixel_hash, dimension);
  const uint32_t index = shuffled_index(h);
  return fixed_to_float(
      reverse_bits(fast_owen_scramble_reversed(index, fast_owen_key(h ^ kSeedX))));
}

inline float SobolSampler::get_1d() {
  return sample_1d_at(m_dimension++);
}

inline Vec2f SobolSampler::sample_2d(int dimension) const {
  // One shuffled index for both coordinates keeps the pair a (0, 2)-sequence; each coordinate
  // gets its own scramble.
  const uint64_t h = dimension_seed(m_pixel_hash, dimension);
  const uint32_t index = shuffled_index(h);
  const uint32_t x = fast_owen_scramble_reversed(index, fast_owen_key(h ^ kSeedX));
  const uint32_t y =
      fast_owen_scramble_reversed(sobol_dim1_bits_reversed(index), fast_owen_key(h ^ kSeedY));
  return {fixed_to_float(reverse_bits(x)), fixed_to_float(reverse_bits(y))};
}

inline Vec2f SobolSampler::get_2d() {
  const Vec2f p = sample_2d(m_dimension);
  m_dimension += 2;
  return p;
}

}  // namespace nrlab
