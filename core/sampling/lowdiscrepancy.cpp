#include "core/sampling/lowdiscrepancy.h"

#include <bit>
#include <vector>

#include "core/base/check.h"
#include "core/math/common.h"
#include "core/sampling/hash.h"

namespace nrlab {

namespace {

/// One keyed round of a bijection of the k-bit integers [0, mask]: each step (xor with a
/// constant, multiplication by an odd number mod 2^k, addition mod 2^k, xorshift to the
/// right) is invertible on its own. Multiplication carries low bits upwards and the shifts
/// carry high bits down. (Without the key-dependent multiplier and addition, the rounds only
/// reach a small subgroup of the permutations of 4 or 8 elements; with them, 4 rounds give
/// about as many distinct permutations of 8 elements over 10^5 seeds as uniform ones would.)
uint32_t permute_round(uint32_t x, uint32_t key, uint32_t mask, int k) {
  x ^= key & mask;
  x = (x * ((key >> 8) | 1u)) & mask;
  x ^= x >> ((k + 1) / 2);
  x = (x + (key >> 20)) & mask;
  x = (x * 0x2c9277b5u) & mask;
  x ^= x >> ((k + 2) / 3);
  return x;
}

}  // namespace

uint32_t permutation_element(uint32_t i, uint32_t n, uint64_t seed) {
  NR_DCHECK(i, <, n);
  if (n <= 1) return 0;
  // Smallest all-ones mask covering n - 1, and its bit count.
  uint32_t mask = std::bit_ceil(n) - 1;
  int k = std::popcount(mask);
  // Four round keys and a rotation offset, all from the seed.
  uint64_t h0 = mix_bits(seed ^ 0x5851f42d4c957f2dull);
  uint64_t h1 = mix_bits(h0 ^ 0x14057b7ef767814full);
  uint64_t h2 = mix_bits(h1 ^ 0x9e3779b97f4a7c15ull);
  const uint32_t keys[4] = {static_cast<uint32_t>(h0), static_cast<uint32_t>(h0 >> 32),
                            static_cast<uint32_t>(h1), static_cast<uint32_t>(h1 >> 32)};
  // Cycle walking: iterating a bijection of [0, mask] from a point below n returns below n
  // (the orbit is a cycle through the start), and since mask < 2n that takes < 2 tries on
  // average. The restriction is a bijection of [0, n).
  do {
    for (uint32_t key : keys) i = permute_round(i, key, mask, k);
  } while (i >= n);
  // A uniformly random rotation makes every image equally likely over seeds. The offset is
  // 32 random bits scaled to [0, n) by a multiply and shift (bias < n / 2^32), which avoids
  // a division.
  auto offset = static_cast<uint32_t>(((h2 >> 32) * n) >> 32);
  uint64_t rotated = uint64_t{i} + offset;  // < 2n
  return static_cast<uint32_t>(rotated >= n ? rotated - n : rotated);
}

uint32_t owen_scramble_base2(uint32_t v, uint64_t seed, int n_bits) {
  NR_DCHECK(n_bits, <=, 32);
  const uint64_t s = mix_bits(seed ^ 0xa0761d6478bd642full);
  uint32_t out = v;
  for (int k = 0; k < n_bits; ++k) {
    // The k leading input bits name the node of the binary tree whose permutation (a flip
    // or not) applies to bit 31 - k; a marker bit above them keeps the names of different
    // depths apart. One mix per node: distinct names give distinct mixer inputs.
    uint64_t prefix = k == 0 ? 0 : static_cast<uint64_t>(v >> (32 - k));
    uint64_t node = prefix | (uint64_t{1} << k);
    // Branch-free: the flips are coin tosses, which a branch would mispredict half the time.
    auto flip = static_cast<uint32_t>(mix_bits(s ^ (node * 0x9e3779b97f4a7c15ull)) >> 63);
    out ^= flip << (31 - k);
  }
  return out;
}

namespace {

/// Digits to compute in `base` so that base^-n_digits <= 2^-24, the spacing of floats just
/// below 1 (and of fixed_to_float): the truncated tail of an Owen-scrambled point is finer
/// than the float it becomes.
int digit_count(int base) {
  int n = 0;
  for (uint64_t p = 1; p < (1ull << 24); p *= static_cast<uint64_t>(base)) ++n;
  return n;
}

/// reversed / base^n_digits as a float in [0, 1): the double quotient is below 1, but can
/// round up to 1 as a float.
float digits_to_float(uint64_t reversed, double inv_base_n) {
  return std::min(static_cast<float>(static_cast<double>(reversed) * inv_base_n), kOneMinusEpsilon);
}

}  // namespace

float radical_inverse(int base, uint64_t index) {
  NR_DCHECK(base, >=, 2);
  const auto b = static_cast<uint64_t>(base);
  uint64_t reversed = 0;
  double inv_base_n = 1;
  while (index != 0) {
    reversed = reversed * b + index % b;
    inv_base_n /= static_cast<double>(base);
    index /= b;
  }
  return digits_to_float(reversed, inv_base_n);
}

float owen_scrambled_radical_inverse(int base, uint64_t index, uint64_t seed) {
  NR_DCHECK(base, >=, 2);
  const auto b = static_cast<uint64_t>(base);
  const int n_digits = digit_count(base);
  // rest: digits not yet consumed; lower: the consumed ones as a number (index mod b^j).
  // lower + b^j names a node of the base-b digit tree uniquely (depth j has the names
  // [b^j, 2 b^j)), and b^j stays below b * 2^24.
  const uint64_t s = mix_bits(seed ^ 0xe7037ed1a0b428dbull);
  uint64_t rest = index, lower = 0, place = 1, reversed = 0;
  double inv_base_n = 1;
  for (int j = 0; j < n_digits; ++j) {
    // Leading zeros of the index are permuted too: that is what spreads the points over the
    // whole interval rather than leaving them near 0.
    auto digit = static_cast<uint32_t>(rest % b);
    rest /= b;
    uint64_t node = mix_bits(s ^ ((lower + place) * 0x9e3779b97f4a7c15ull));
    reversed = reversed * b + permutation_element(digit, static_cast<uint32_t>(base), node);
    inv_base_n /= static_cast<double>(base);
    lower += digit * place;
    place *= b;
  }
  return digits_to_float(reversed, inv_base_n);
}

int prime(int i) {
  NR_CHECK(i, >=, 0);
  NR_CHECK(i, <, kPrimeCount);
  // The 1024th prime is 8161; sieve a little beyond it once.
  static const std::vector<int> primes = [] {
    constexpr int kLimit = 8192;
    std::vector<bool> composite(kLimit + 1, false);
    std::vector<int> out;
    for (int p = 2; p <= kLimit && static_cast<int>(out.size()) < kPrimeCount; ++p) {
      if (composite[static_cast<size_t>(p)]) continue;
      out.push_back(p);
      for (int m = p * p; m <= kLimit; m += p) composite[static_cast<size_t>(m)] = true;
    }
    return out;
  }();
  NR_CHECK(static_cast<int>(primes.size()), ==, kPrimeCount);
  return primes[static_cast<size_t>(i)];
}

}  // namespace nrlab
