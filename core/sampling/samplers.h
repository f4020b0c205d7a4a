// The built-in samplers. Create them through create_sampler(); the classes are public so that
// code which needs one particular sampler (a test, a light-baking pass) can build it directly.
#pragma once

#include <span>

#include "core/sampling/lowdiscrepancy.h"
#include "core/sampling/pcg32.h"
#include "core/sampling/sampler.h"

namespace nrlab {

/// Raised whenever a built-in sampler's values change (revision 2: the sobol sampler derives
/// a draw's keys from one hash). Part of the cache key of rendered datasets.
inline constexpr int kSamplerSequenceRevision = 2;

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
/// its own key (a fast nested scramble); a 1D draw is the scrambled van der Corput sequence. With
/// a power-of-two spp the samples of every 2D draw form a (0, m, 2)-net; other counts take the
/// first spp points. One 64-bit hash per draw gives all its keys (see dimension_keys()).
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

  /// The same for many pixel samples at once: for each k, what samplers[which[k]] would return
  /// from its current dimension on for the draws `pattern` lists in order (1 = a 1D, 2 = a 2D
  /// draw), coordinate c of them written to out[c * stride + k]. Dimension counters are not
  /// moved. The samplers must be clones of one SobolSampler. With AVX-512 (and GFNI) eight
  /// pixel samples at the same dimension go through each step together; the values are the
  /// same bits either way.
  static void draw_ahead(std::span<Sampler* const> samplers, std::span<const uint32_t> which,
                         std::span<const int> pattern, float* out, size_t stride);

 private:
  /// The keys of one draw (dimension, or dimension pair) of one pixel sample: one mix of the
  /// pixel's hash, whose 64 bits give the index shuffle's key (low half; the whole hash seeds
  /// the general permutation when spp is not a power of two) and the first coordinate's
  /// scramble key (high half); the second coordinate's key is the high half of the hash times
  /// an odd constant. One hash instead of one per key: a third of the draw's cost.
  struct Keys {
    uint64_t hash;
    uint32_t x, y;
  };
  static Keys dimension_keys(uint64_t pixel_hash, int dimension) {
    const uint64_t h =
        mix_bits(pixel_hash ^ (static_cast<uint64_t>(dimension) * 0x9e3779b97f4a7c15ull));
    return {h, static_cast<uint32_t>(h >> 32),
            static_cast<uint32_t>((h * 0xd1342543de82ef95ull) >> 32)};
  }

  Vec2f sample_2d(int dimension) const;
  /// The sample index seen by the draw whose hash is `h`: a seeded permutation of [0, spp).
  uint32_t shuffled_index(uint64_t h) const;

  SamplerConfig m_config;
  int m_log2_spp = -1;        ///< log2(spp) when spp is a power of two, else -1
  uint64_t m_pixel_hash = 0;  ///< hash(pixel, seed), computed once per pixel sample
  int m_sample_index = 0;
  /// With spp = 2^m (m > 0): reverse_bits(sample index << (32 - m)), the input of the index
  /// shuffle's scramble, which is the same for every dimension of the sample.
  uint32_t m_index_reversed = 0;
  int m_dimension = 2;
};

// Every value below equals sobol_sample_keyed(shuffled_index, dim, key) on the
// nested-scrambled index, computed with the bit reversals that cancel removed: the index
// shuffle's scramble starts from the reversed index (kept per sample), dimension 0's bits are
// the reversed index, which the scrambler reverses back, and dimension 1's reversed bits come
// from a table (sobol_dim1_bits_reversed()).

inline uint32_t SobolSampler::shuffled_index(uint64_t h) const {
  // With spp = 2^m, a nested scramble of the m-bit index is a permutation of [0, spp) at a
  // fraction of permutation_element's cost; any other spp takes the general permutation.
  if (m_log2_spp == 0) return 0;
  if (m_log2_spp > 0)
    return reverse_bits(fast_owen_scramble_reversed(m_index_reversed, static_cast<uint32_t>(h))) >>
           (32 - m_log2_spp);
  return permutation_element(static_cast<uint32_t>(m_sample_index),
                             static_cast<uint32_t>(m_config.spp), h);
}

inline float SobolSampler::sample_1d_at(int dimension) const {
  // Shuffle which of the first spp points this sample gets, then scramble the point.
  const Keys k = dimension_keys(m_pixel_hash, dimension);
  const uint32_t index = shuffled_index(k.hash);
  return fixed_to_float(reverse_bits(fast_owen_scramble_reversed(index, k.x)));
}

inline float SobolSampler::get_1d() {
  return sample_1d_at(m_dimension++);
}

inline Vec2f SobolSampler::sample_2d(int dimension) const {
  // One shuffled index for both coordinates keeps the pair a (0, 2)-sequence; each coordinate
  // gets its own scramble.
  const Keys k = dimension_keys(m_pixel_hash, dimension);
  const uint32_t index = shuffled_index(k.hash);
  const uint32_t x = fast_owen_scramble_reversed(index, k.x);
  const uint32_t y = fast_owen_scramble_reversed(sobol_dim1_bits_reversed(index), k.y);
  return {fixed_to_float(reverse_bits(x)), fixed_to_float(reverse_bits(y))};
}

inline Vec2f SobolSampler::get_2d() {
  const Vec2f p = sample_2d(m_dimension);
  m_dimension += 2;
  return p;
}

}  // namespace nrlab
