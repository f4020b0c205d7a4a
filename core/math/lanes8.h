// Helpers shared by the eight-lane AVX2 kernels that repeat scalar code over eight points at
// once (LightSet::choose_and_sample(), MaterialBxdfs::diffuse_ahead()). Empty without AVX2.
#pragma once

#ifdef __AVX2__
#include <immintrin.h>

#include <cstddef>
#include <cstdint>

namespace nrlab::lanes8 {

/// Bit k set for each lane k < `lanes` (at most 8) whose byte active[k] is non-zero; reads
/// only those bytes.
inline int active_bits(const uint8_t* active, size_t lanes) {
  if (lanes == 8)
    return ~_mm_movemask_epi8(_mm_cmpeq_epi8(
               _mm_loadl_epi64(reinterpret_cast<const __m128i*>(active)), _mm_setzero_si128())) &
           0xff;
  int bits = 0;
  for (size_t k = 0; k < lanes; ++k) bits |= static_cast<int>(active[k] != 0) << k;
  return bits;
}

/// All ones in lane k where bit k of `bits` is set, zeros elsewhere.
inline __m256i mask(int bits) {
  const __m256i lane_bit = _mm256_setr_epi32(1, 2, 4, 8, 16, 32, 64, 128);
  return _mm256_cmpeq_epi32(_mm256_and_si256(_mm256_set1_epi32(bits), lane_bit), lane_bit);
}

/// Lane k holds k * stride: gather offsets into records `stride` elements apart.
inline __m256i strided(int stride) {
  return _mm256_mullo_epi32(_mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7), _mm256_set1_epi32(stride));
}

}  // namespace nrlab::lanes8
#endif
