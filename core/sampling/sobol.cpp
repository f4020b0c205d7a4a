#include <bit>

#if defined(__AVX512F__)
#include <immintrin.h>
#endif

#include "core/config/config.h"
#include "core/sampling/lowdiscrepancy.h"
#include "core/sampling/samplers.h"

namespace nrlab {

SobolSampler::SobolSampler(SamplerConfig config) : m_config(config) {
  if (config.spp > 0 && std::has_single_bit(static_cast<uint32_t>(config.spp)))
    m_log2_spp = std::countr_zero(static_cast<uint32_t>(config.spp));
}

std::unique_ptr<Sampler> SobolSampler::from_config(const Config& cfg) {
  return std::make_unique<SobolSampler>(SamplerConfig::from_config(cfg));
}

void SobolSampler::start_pixel_sample(Vec2i pixel, int sample_index, int dimension) {
  // The shuffle is a permutation of the spp sample indices.
  NR_CHECK(sample_index, >=, 0);
  NR_CHECK(sample_index, <, m_config.spp);
  m_pixel_hash = hash(pixel, m_config.seed);
  m_sample_index = sample_index;
  if (m_log2_spp > 0)
    m_index_reversed = reverse_bits(static_cast<uint32_t>(sample_index) << (32 - m_log2_spp));
  m_dimension = std::max(dimension, 2);
}

namespace {

#if defined(__AVX512F__) && defined(__AVX512DQ__) && defined(__AVX512VL__) && defined(__GFNI__)
#define NRLAB_SOBOL_AVX512 1
// GCC 12 warns about the _mm*_undefined_*() pass-through operands inside its own AVX-512
// headers (a false positive, GCC bug 105593).
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
// Eight lanes of the scalar steps in samplers.h / lowdiscrepancy.h, operation for operation.

inline __m512i mix_bits_x8(__m512i v) {
  v = _mm512_xor_si512(v, _mm512_srli_epi64(v, 33));
  v = _mm512_mullo_epi64(v, _mm512_set1_epi64(static_cast<long long>(0xff51afd7ed558ccdull)));
  v = _mm512_xor_si512(v, _mm512_srli_epi64(v, 33));
  v = _mm512_mullo_epi64(v, _mm512_set1_epi64(static_cast<long long>(0xc4ceb9fe1a85ec53ull)));
  return _mm512_xor_si512(v, _mm512_srli_epi64(v, 33));
}

inline __m256i reverse_bits_x8(__m256i v) {
  const __m256i mirrored =
      _mm256_gf2p8affine_epi64_epi8(v, _mm256_set1_epi64x(0x8040201008040201ll), 0);
  const __m256i bswap = _mm256_setr_epi8(3, 2, 1, 0, 7, 6, 5, 4, 11, 10, 9, 8, 15, 14, 13, 12, 3,
                                         2, 1, 0, 7, 6, 5, 4, 11, 10, 9, 8, 15, 14, 13, 12);
  return _mm256_shuffle_epi8(mirrored, bswap);
}

inline __m256i scramble_reversed_x8(__m256i v, __m256i key) {
  v = _mm256_xor_si256(v, _mm256_mullo_epi32(v, _mm256_set1_epi32(0x3d20adea)));
  v = _mm256_add_epi32(v, key);
  v = _mm256_mullo_epi32(v, _mm256_or_si256(_mm256_srli_epi32(key, 16), _mm256_set1_epi32(1)));
  v = _mm256_xor_si256(v, _mm256_mullo_epi32(v, _mm256_set1_epi32(0x05526c56)));
  return _mm256_xor_si256(v, _mm256_mullo_epi32(v, _mm256_set1_epi32(0x53a22864)));
}

inline __m256 fixed_to_float_x8(__m256i bits) {
  return _mm256_mul_ps(_mm256_cvtepi32_ps(_mm256_srli_epi32(bits, 8)), _mm256_set1_ps(0x1p-24f));
}

/// sobol_dim1_bits_reversed() of indices below 2^log2_spp: one table per byte in use.
inline __m256i sobol_dim1_reversed_x8(__m256i index, int log2_spp) {
  const auto& t = detail::kSobolDim1Reversed;
  __m256i bits = _mm256_setzero_si256();
  const __m256i byte = _mm256_set1_epi32(0xff);
  for (int q = 0; q * 8 < log2_spp; ++q) {
    const __m256i b = _mm256_and_si256(_mm256_srli_epi32(index, 8 * q), byte);
    bits = _mm256_xor_si256(
        bits, _mm256_i32gather_epi32(reinterpret_cast<const int*>(t[static_cast<size_t>(q)].data()), b, 4));
  }
  return bits;
}
#endif

}  // namespace

void SobolSampler::draw_ahead(std::span<Sampler* const> samplers, std::span<const uint32_t> which,
                              std::span<const int> pattern, float* out, size_t stride) {
  const size_t n = which.size();
  auto get = [&](size_t k) -> const SobolSampler& {
    return static_cast<const SobolSampler&>(*samplers[which[k]]);
  };
  // One pixel sample at a time, through the scalar draws.
  auto scalar = [&](size_t k) {
    const SobolSampler& s = get(k);
    int d = s.m_dimension;
    float* o = out + k;
    for (const int kind : pattern) {
      if (kind == 1) {
        *o = s.sample_1d_at(d);
        o += stride;
        d += 1;
      } else {
        const Vec2f v = s.sample_2d(d);
        o[0] = v.x;
        o[stride] = v.y;
        o += 2 * stride;
        d += 2;
      }
    }
  };
  size_t k = 0;
#if defined(NRLAB_SOBOL_AVX512)
  // Eight at a time when spp is a power of two above 1 (the nested-scramble shuffle) and the
  // eight are at one dimension (a wavefront's paths are).
  if (n > 0 && get(0).m_log2_spp > 0) {
    const int m = get(0).m_log2_spp;
    const __m128i index_shift = _mm_cvtsi32_si128(32 - m);
    alignas(64) uint64_t pixel_hash[8];
    alignas(32) uint32_t index_reversed[8];
    for (; k + 8 <= n; k += 8) {
      const int d0 = get(k).m_dimension;
      bool same = true;
      for (size_t j = 0; j < 8; ++j) {
        const SobolSampler& s = get(k + j);
        pixel_hash[j] = s.m_pixel_hash;
        index_reversed[j] = s.m_index_reversed;
        same &= s.m_dimension == d0;
      }
      if (!same) {
        for (size_t j = 0; j < 8; ++j) scalar(k + j);
        continue;
      }
      const __m512i ph = _mm512_load_si512(pixel_hash);
      const __m256i ir = _mm256_load_si256(reinterpret_cast<const __m256i*>(index_reversed));
      float* o = out + k;
      int d = d0;
      for (const int kind : pattern) {
        // dimension_keys() and shuffled_index() of the scalar draw.
        const __m512i h = mix_bits_x8(_mm512_xor_si512(
            ph, _mm512_set1_epi64(static_cast<long long>(static_cast<uint64_t>(d) *
                                                         0x9e3779b97f4a7c15ull))));
        const __m256i key_shuffle = _mm512_cvtepi64_epi32(h);
        const __m256i key_x = _mm512_cvtepi64_epi32(_mm512_srli_epi64(h, 32));
        const __m256i index =
            _mm256_srl_epi32(reverse_bits_x8(scramble_reversed_x8(ir, key_shuffle)), index_shift);
        _mm256_storeu_ps(o, fixed_to_float_x8(reverse_bits_x8(scramble_reversed_x8(index, key_x))));
        o += stride;
        if (kind == 2) {
          const __m256i key_y = _mm512_cvtepi64_epi32(_mm512_srli_epi64(
              _mm512_mullo_epi64(h, _mm512_set1_epi64(static_cast<long long>(0xd1342543de82ef95ull))),
              32));
          const __m256i y = scramble_reversed_x8(sobol_dim1_reversed_x8(index, m), key_y);
          _mm256_storeu_ps(o, fixed_to_float_x8(reverse_bits_x8(y)));
          o += stride;
        }
        d += kind;
      }
    }
  }
#endif
  for (; k < n; ++k) scalar(k);
}

std::unique_ptr<Sampler> SobolSampler::clone() const {
  return std::make_unique<SobolSampler>(*this);
}

std::string SobolSampler::to_string() const {
  return format("SobolSampler[spp={}, seed={}]", m_config.spp, m_config.seed);
}

}  // namespace nrlab
