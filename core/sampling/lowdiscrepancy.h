// Building blocks of the quasi-Monte Carlo samplers: hash-based permutations, Owen scrambling
// (Owen 1995, "Randomly permuted (t,m,s)-nets and (t,s)-sequences"), radical inverses for the
// Halton sequence and the first two Sobol dimensions.
//
// Owen scrambling permutes every digit of a point by a permutation chosen from the digits
// above it. It keeps every net/stratification property of the sequence, makes each point
// uniformly distributed over [0, 1), and (with the seed taken from hash(pixel, dimension))
// decorrelates pixels and dimensions. Here each per-digit permutation is keyed by
// hash(seed, digit position, leading input digits), so no tables are needed.
#pragma once

#include <array>
#include <cstdint>

#if defined(__GFNI__)
#include <immintrin.h>
#endif

#include "core/sampling/hash.h"

namespace nrlab {

/// The image of `i` under a pseudo-random permutation of [0, n) selected by `seed` (a bijection
/// for each fixed seed and n; over seeds, each image is equally likely). Needs i < n.
/// Cycle-walks a keyed bijection of the smallest power-of-two range >= n, then rotates by a
/// seed-derived offset (the idea of Kensler 2013, "Correlated multi-jittered sampling").
uint32_t permutation_element(uint32_t i, uint32_t n, uint64_t seed);

/// The bits of `v` in reverse order (bit 0 becomes bit 31). Inline: the samplers call it for
/// every coordinate. With GFNI one affine transform over GF(2) mirrors the bits of every byte
/// (3 instructions instead of 13); the byte swap does the rest. Both give the same result.
inline uint32_t reverse_bits(uint32_t v) {
#if defined(__GFNI__)
  const __m128i x = _mm_gf2p8affine_epi64_epi8(_mm_cvtsi32_si128(static_cast<int>(v)),
                                               _mm_set1_epi64x(0x8040201008040201ll), 0);
  return __builtin_bswap32(static_cast<uint32_t>(_mm_cvtsi128_si32(x)));
#else
  v = __builtin_bswap32(v);
  v = ((v >> 4) & 0x0f0f0f0fu) | ((v & 0x0f0f0f0fu) << 4);
  v = ((v >> 2) & 0x33333333u) | ((v & 0x33333333u) << 2);
  return ((v >> 1) & 0x55555555u) | ((v & 0x55555555u) << 1);
#endif
}

/// A 32-bit binary fraction in [0, 1) as a float in [0, 1): the top 24 bits times 2^-24, so
/// rounding can never give 1.
inline float fixed_to_float(uint32_t bits) {
  return static_cast<float>(bits >> 8) * 0x1p-24f;
}

/// Owen scrambling of a 32-bit binary fraction (bit 31 is the first digit after the point):
/// each of the leading `n_bits` digits is flipped or not according to a hash of the seed and
/// the digits above it; the remaining low bits pass through unchanged.
uint32_t owen_scramble_base2(uint32_t v, uint64_t seed, int n_bits = 32);

/// A fast nested scrambling of a 32-bit binary fraction (the hash-based construction of Laine
/// and Karras 2011 with the constants of Vegdahl 2021, as pbrt-v4's FastOwenScrambler): in
/// bit-reversed order every step only carries information from lower to higher bits and is a
/// bijection, so output digit k depends only on input digits 0..k and each level is a
/// permutation — the property that preserves (t, m, s)-nets. About ten instructions instead of
/// one hash per digit; the sobol sampler uses it.
///
/// Split in two for callers that keep their values bit-reversed between steps (the sobol
/// sampler): fast_owen_scramble_base2(v, seed) ==
/// reverse_bits(fast_owen_scramble_reversed(reverse_bits(v), fast_owen_key(seed))).
inline uint32_t fast_owen_key(uint64_t seed) {
  return static_cast<uint32_t>(mix_bits(seed ^ 0x2545f4914f6cdd1dull));
}
/// The scramble on a bit-reversed fraction (first digit in bit 0), with the key of
/// fast_owen_key(); the result is bit-reversed too.
inline uint32_t fast_owen_scramble_reversed(uint32_t v, uint32_t key) {
  // x ^= x * even and x *= odd only move information upwards; x += s carries upwards.
  v ^= v * 0x3d20adeau;
  v += key;
  v *= (key >> 16) | 1u;
  v ^= v * 0x05526c56u;
  v ^= v * 0x53a22864u;
  return v;
}
/// The scramble of a fraction in the usual bit order with a ready 32-bit key (the sobol
/// sampler derives its keys from one hash per dimension).
inline uint32_t fast_owen_scramble_keyed(uint32_t v, uint32_t key) {
  return reverse_bits(fast_owen_scramble_reversed(reverse_bits(v), key));
}
inline uint32_t fast_owen_scramble_base2(uint32_t v, uint64_t seed) {
  return fast_owen_scramble_keyed(v, fast_owen_key(seed));
}

/// Dimension 0 (van der Corput) and dimension 1 of the Sobol sequence as 32-bit fractions.
/// Dimension 1's generator matrix is Pascal's triangle mod 2, whose columns follow from
/// v_{k+1} = v_k ^ (v_k >> 1), so neither needs a table of direction numbers.
inline uint32_t sobol_dim0_bits(uint32_t index) {
  return reverse_bits(index);
}
inline uint32_t sobol_dim1_bits(uint32_t index) {
  uint32_t v = 1u << 31, bits = 0;
  for (; index != 0; index >>= 1, v ^= v >> 1)
    if (index & 1u) bits ^= v;
  return bits;
}

namespace detail {
/// reverse_bits(sobol_dim1_bits(b << (8 k))) for every byte b and k = 0..3.
inline constexpr std::array<std::array<uint32_t, 256>, 4> kSobolDim1Reversed = [] {
  std::array<std::array<uint32_t, 256>, 4> t{};
  // Column j of the generator matrix (the image of index bit j), reversed: bit 31 - i of the
  // column becomes bit i, so v ^= v >> 1 becomes v ^= v << 1.
  uint32_t col[32] = {};
  uint32_t v = 1u;
  for (int j = 0; j < 32; ++j, v ^= v << 1) col[j] = v;
  for (int k = 0; k < 4; ++k)
    for (uint32_t b = 0; b < 256; ++b) {
      uint32_t bits = 0;
      for (int j = 0; j < 8; ++j)
        if (b & (1u << j)) bits ^= col[8 * k + j];
      t[static_cast<size_t>(k)][b] = bits;
    }
  return t;
}();
}  // namespace detail

/// reverse_bits(sobol_dim1_bits(index)) by table: the generator matrix is linear over GF(2),
/// so the bytes of the index contribute independently (four loads, no data-dependent branch).
inline uint32_t sobol_dim1_bits_reversed(uint32_t index) {
  const auto& t = detail::kSobolDim1Reversed;
  return t[0][index & 0xffu] ^ t[1][(index >> 8) & 0xffu] ^ t[2][(index >> 16) & 0xffu] ^
         t[3][index >> 24];
}

/// Point `index` of Sobol dimension `dim` (0 or 1), Owen-scrambled with `seed` (or with a
/// ready scrambler key); in [0, 1).
/// For each m, the points 0 .. 2^m - 1 of the two dimensions form a (0, m, 2)-net: every
/// elementary interval of area 2^-m holds exactly one point, scrambled or not.
inline float sobol_sample_keyed(uint32_t index, int dim, uint32_t key) {
  const uint32_t bits = dim == 0 ? sobol_dim0_bits(index) : sobol_dim1_bits(index);
  return fixed_to_float(fast_owen_scramble_keyed(bits, key));
}
inline float sobol_sample(uint32_t index, int dim, uint64_t seed) {
  return sobol_sample_keyed(index, dim, fast_owen_key(seed));
}

/// The radical inverse of `index` in `base` (digits mirrored about the point), in [0, 1).
float radical_inverse(int base, uint64_t index);
/// Owen-scrambled radical inverse: each base-`base` digit permuted by a permutation chosen
/// from hash(seed, digit position, lower digits of index). In [0, 1); for each m, the points
/// 0 .. base^m - 1 hit every interval [k base^-m, (k+1) base^-m) exactly once.
float owen_scrambled_radical_inverse(int base, uint64_t index, uint64_t seed);

/// Number of primes prime(i) can return.
inline constexpr int kPrimeCount = 1024;
/// The i-th prime (prime(0) = 2), i in [0, kPrimeCount); computed once by a sieve.
int prime(int i);

}  // namespace nrlab
