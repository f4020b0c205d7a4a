// Permutations, Owen scrambling, radical inverses, Sobol nets and primes.
#include <algorithm>
#include <set>
#include <vector>

#include "core/base/error.h"
#include "core/sampling/hash.h"
#include "core/sampling/lowdiscrepancy.h"
#include "tests/testing/testing.h"

namespace nrlab {
namespace {

TEST(Permutation, IsABijectionForEverySizeAndSeed) {
  for (uint32_t n = 1; n <= 300; ++n) {
    for (uint64_t seed : {uint64_t{0}, uint64_t{1}, hash(n), hash(n, 7), ~uint64_t{0}}) {
      std::vector<int> hits(n, 0);
      for (uint32_t i = 0; i < n; ++i) {
        uint32_t p = permutation_element(i, n, seed);
        ASSERT_LT(p, n);
        ++hits[p];
      }
      for (uint32_t i = 0; i < n; ++i) ASSERT_EQ(hits[i], 1) << "n " << n << " seed " << seed;
    }
  }
  // Large sizes too (cycle walking over a mask just above n).
  for (uint32_t n : {65537u, 100000u}) {
    std::vector<char> hit(n, 0);
    for (uint32_t i = 0; i < n; ++i) hit[permutation_element(i, n, 42)] = 1;
    EXPECT_EQ(std::count(hit.begin(), hit.end(), 1), static_cast<long>(n));
  }
}

/// Distinct permutations of [0, n) among those of `seeds` consecutive seeds.
size_t distinct_permutations(uint32_t n, int seeds) {
  std::set<std::vector<uint32_t>> seen;
  for (int s = 0; s < seeds; ++s) {
    std::vector<uint32_t> p;
    for (uint32_t i = 0; i < n; ++i) p.push_back(permutation_element(i, n, hash(s)));
    seen.insert(p);
  }
  return seen.size();
}

TEST(Permutation, SeedsReachManyPermutations) {
  // A family of permutations that is too small correlates dimensions that should be
  // independent. All 4! and 5! permutations appear; of 8! = 40320, 10^5 uniform draws would
  // hit 40320 (1 - exp(-10^5 / 40320)) = 36940 distinct ones (standard deviation ~60), and
  // the hash-based family must come within 5% of that; of 16!, 1000 draws never repeat.
  EXPECT_EQ(distinct_permutations(4, 2000), 24u);
  EXPECT_EQ(distinct_permutations(5, 20000), 120u);
  EXPECT_GE(distinct_permutations(8, 100000), 35000u);
  EXPECT_EQ(distinct_permutations(16, 1000), 1000u);
}

TEST(LowDiscrepancy, ReverseBits) {
  EXPECT_EQ(reverse_bits(0), 0u);
  EXPECT_EQ(reverse_bits(1), 0x80000000u);
  EXPECT_EQ(reverse_bits(0x80000000u), 1u);
  EXPECT_EQ(reverse_bits(0x0000f00du), 0xb00f0000u);
  EXPECT_EQ(fixed_to_float(0xffffffffu), kOneMinusEpsilon);
}

TEST(LowDiscrepancy, RadicalInverseKnownValues) {
  EXPECT_EQ(radical_inverse(2, 0), 0.f);
  EXPECT_EQ(radical_inverse(2, 1), 0.5f);
  EXPECT_EQ(radical_inverse(2, 2), 0.25f);
  EXPECT_EQ(radical_inverse(2, 3), 0.75f);
  EXPECT_FLOAT_EQ(radical_inverse(3, 1), 1.f / 3);
  EXPECT_FLOAT_EQ(radical_inverse(3, 2), 2.f / 3);
  EXPECT_FLOAT_EQ(radical_inverse(3, 3), 1.f / 9);
  EXPECT_FLOAT_EQ(radical_inverse(5, 7), 2.f / 5 + 1.f / 25);
  // Base 2 agrees with the bit-reversal of Sobol dimension 0.
  for (uint32_t i = 0; i < 1000; ++i)
    EXPECT_EQ(radical_inverse(2, i), fixed_to_float(sobol_dim0_bits(i)));
}

/// Whether points, one per elementary interval, fill the b^m intervals [k b^-m, (k+1) b^-m).
bool stratified(const std::vector<float>& points, int intervals) {
  std::vector<int> count(static_cast<size_t>(intervals), 0);
  for (float p : points) {
    if (!(p >= 0.f && p < 1.f)) return false;
    ++count[static_cast<size_t>(
        std::min(static_cast<int>(p * static_cast<float>(intervals)), intervals - 1))];
  }
  return std::all_of(count.begin(), count.end(), [](int c) { return c == 1; });
}

TEST(LowDiscrepancy, OwenScrambledRadicalInverseStaysStratified) {
  for (int base : {2, 3, 5, 7, 11}) {
    for (uint64_t seed : {uint64_t{1}, hash(base), hash(base, 3)}) {
      int n = 1;
      for (int m = 1; n * base <= 2000; ++m) {
        n *= base;
        std::vector<float> pts;
        for (int i = 0; i < n; ++i)
          pts.push_back(owen_scrambled_radical_inverse(base, static_cast<uint64_t>(i), seed));
        EXPECT_TRUE(stratified(pts, n)) << "base " << base << " m " << m;
      }
    }
  }
  // Scrambling actually changes the points, and differently for different seeds.
  EXPECT_NE(owen_scrambled_radical_inverse(3, 5, 1), owen_scrambled_radical_inverse(3, 5, 2));
  EXPECT_NE(owen_scrambled_radical_inverse(3, 5, 1), radical_inverse(3, 5));
  // A base near the last prime still gives values in [0, 1).
  for (uint64_t i = 0; i < 100; ++i) {
    float v = owen_scrambled_radical_inverse(prime(kPrimeCount - 1), i * 977, i);
    EXPECT_GE(v, 0.f);
    EXPECT_LT(v, 1.f);
  }
}

/// Whether the first 2^m points of (dim 0, dim 1) hold one point in every elementary
/// interval [a 2^-j, (a+1) 2^-j) x [b 2^-(m-j), (b+1) 2^-(m-j)), for every j.
bool is_02_net(const std::vector<Vec2f>& pts, int m) {
  const int n = 1 << m;
  for (int j = 0; j <= m; ++j) {
    const int nx = 1 << j, ny = 1 << (m - j);
    std::vector<int> count(static_cast<size_t>(n), 0);
    for (const Vec2f& p : pts) {
      int ix = static_cast<int>(p.x * static_cast<float>(nx)),
          iy = static_cast<int>(p.y * static_cast<float>(ny));
      ++count[static_cast<size_t>(iy * nx + ix)];
    }
    for (int c : count)
      if (c != 1) return false;
  }
  return true;
}

TEST(LowDiscrepancy, SobolFirstTwoDimensionsAreA02Sequence) {
  // Known first points of Sobol dimension 1 in index (not Gray-code) order.
  const float dim1[] = {0, 0.5f, 0.75f, 0.25f, 0.625f, 0.125f, 0.375f, 0.875f};
  for (uint32_t i = 0; i < 8; ++i) EXPECT_EQ(fixed_to_float(sobol_dim1_bits(i)), dim1[i]) << i;
  for (int m = 0; m <= 10; ++m) {
    std::vector<Vec2f> plain, scrambled;
    for (uint32_t i = 0; i < (1u << m); ++i) {
      plain.push_back({fixed_to_float(sobol_dim0_bits(i)), fixed_to_float(sobol_dim1_bits(i))});
      scrambled.push_back({sobol_sample(i, 0, hash(m, 0)), sobol_sample(i, 1, hash(m, 1))});
    }
    EXPECT_TRUE(is_02_net(plain, m)) << "m = " << m;
    EXPECT_TRUE(is_02_net(scrambled, m)) << "m = " << m;
  }
  // Owen scrambling with different seeds moves the points.
  EXPECT_NE(owen_scramble_base2(0x12345678u, 1), owen_scramble_base2(0x12345678u, 2));
}

TEST(LowDiscrepancy, BitReversalAndTheReversedSobolTableMatchTheirDefinitions) {
  // reverse_bits() (GFNI or shifts) against a loop; the dimension-1 table against the
  // recurrence; and the split scrambler against the whole one.
  uint64_t x = 0x853c49e6748fea9bull;
  for (int k = 0; k < 20000; ++k) {
    x = mix_bits(x + 1);
    const auto v = static_cast<uint32_t>(x);
    uint32_t naive = 0;
    for (int b = 0; b < 32; ++b) naive |= ((v >> b) & 1u) << (31 - b);
    ASSERT_EQ(reverse_bits(v), naive) << v;
    // Small indices (what samplers use) and arbitrary ones.
    for (uint32_t i : {v & 0xffu, v & 0xffffu, v}) {
      ASSERT_EQ(sobol_dim1_bits_reversed(i), reverse_bits(sobol_dim1_bits(i))) << i;
    }
    ASSERT_EQ(fast_owen_scramble_base2(v, x >> 7),
              reverse_bits(fast_owen_scramble_reversed(reverse_bits(v), fast_owen_key(x >> 7))));
  }
}

TEST(LowDiscrepancy, Primes) {
  EXPECT_EQ(prime(0), 2);
  EXPECT_EQ(prime(1), 3);
  EXPECT_EQ(prime(2), 5);
  EXPECT_EQ(prime(24), 97);
  EXPECT_EQ(prime(99), 541);
  EXPECT_EQ(prime(999), 7919);
  EXPECT_EQ(prime(kPrimeCount - 1), 8161);
  NR_EXPECT_THROW_MSG(prime(kPrimeCount), InternalError, "i < kPrimeCount");
}

TEST(LowDiscrepancy, FastOwenScrambleIsANestedScrambling) {
  // Every prefix of k output bits is a bijective function of the same k input bits: inputs
  // that agree on their top k bits agree on the top k output bits, and the 2^k prefixes map to
  // 2^k distinct prefixes.
  for (uint64_t seed : {0ull, 1ull, 12345ull, 0xdeadbeefull}) {
    for (int k : {1, 4, 8, 12, 16}) {
      std::vector<bool> seen(size_t{1} << k, false);
      for (uint32_t prefix = 0; prefix < (1u << k); ++prefix) {
        uint32_t base = prefix << (32 - k);
        uint32_t out = fast_owen_scramble_base2(base, seed) >> (32 - k);
        ASSERT_FALSE(seen[out]) << "seed " << seed << " k " << k;
        seen[out] = true;
        // Lower bits do not change the prefix of the output.
        for (uint32_t low : {1u, 0x1234u, (1u << (32 - k)) - 1}) {
          uint32_t v = base | (low & ((1u << (32 - k)) - 1));
          ASSERT_EQ(fast_owen_scramble_base2(v, seed) >> (32 - k), out);
        }
      }
    }
  }
  EXPECT_NE(fast_owen_scramble_base2(0x12345678u, 1), fast_owen_scramble_base2(0x12345678u, 2));
}

}  // namespace
}  // namespace nrlab
