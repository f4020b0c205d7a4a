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

#include <cstdint>

namespace nrlab {

/// The image of `i` under a pseudo-random permutation of [0, n) selected by `seed` (a bijection
/// for each fixed seed and n; over seeds, each image is equally likely). Needs i < n.
/// Cycle-walks a keyed bijection of the smallest power-of-two range >= n, then rotates by a
/// seed-derived offset (the idea of Kensler 2013, "Correlated multi-jittered sampling").
uint32_t permutation_element(uint32_t i, uint32_t n, uint64_t seed);

/// The bits of `v` in reverse order (bit 0 becomes bit 31).
uint32_t reverse_bits(uint32_t v);

/// A 32-bit binary fraction in [0, 1) as a float in [0, 1): the top 24 bits times 2^-24, so
/// rounding can never give 1.
inline float fixed_to_float(uint32_t bits) {
  return static_cast<float>(bits >> 8) * 0x1p-24f;
}

/// Owen scrambling of a 32-bit binary fraction (bit 31 is the first digit after the point):
/// each of the leading `n_bits` digits is flipped or not according to a hash of the seed and
/// the digits above it; the remaining low bits pass through unchanged.
uint32_t owen_scramble_base2(uint32_t v, uint64_t seed, int n_bits = 32);

/// Dimension 0 (van der Corput) and dimension 1 of the Sobol sequence as 32-bit fractions.
/// Dimension 1's generator matrix is Pascal's triangle mod 2, whose columns follow from
/// v_{k+1} = v_k ^ (v_k >> 1), so neither needs a table of direction numbers.
inline uint32_t sobol_dim0_bits(uint32_t index) {
  return reverse_bits(index);
}
uint32_t sobol_dim1_bits(uint32_t index);

/// Point `index` of Sobol dimension `dim` (0 or 1), Owen-scrambled with `seed`; in [0, 1).
/// For each m, the points 0 .. 2^m - 1 of the two dimensions form a (0, m, 2)-net: every
/// elementary interval of area 2^-m holds exactly one point, scrambled or not.
float sobol_sample(uint32_t index, int dim, uint64_t seed);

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
