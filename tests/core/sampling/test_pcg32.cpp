// PCG32 known answers, jump-ahead, bounded integers and floats; the hash functions.
#include <bit>
#include <set>

#include "core/sampling/hash.h"
#include "core/sampling/pcg32.h"
#include "tests/testing/testing.h"

namespace nrlab {
namespace {

// Reference outputs from an independent Python re-implementation of O'Neill's pcg32_srandom_r
// and pcg32_random_r (run once, not part of the build). The (42, 54) row is also the output
// printed by O'Neill's pcg32-demo.
TEST(Pcg32, KnownOutputs) {
  Pcg32 a(42, 54);
  for (uint32_t expected :
       {0xa15c02b7u, 0x7b47f409u, 0xba1d3330u, 0x83d2f293u, 0xbfa4784bu, 0xcbed606eu})
    EXPECT_EQ(a.next_u32(), expected);
  Pcg32 b(0, 0);
  for (uint32_t expected :
       {0xe4c14788u, 0x379c6516u, 0x5c4ab3bbu, 0x601d23e0u, 0x1c382b8cu, 0xd1faab16u})
    EXPECT_EQ(b.next_u32(), expected);
  Pcg32 c;  // default seed and stream
  for (uint32_t expected : {0x1bbeb4f2u, 0xe82e89e9u, 0x681cfdebu, 0xe00fa2ecu})
    EXPECT_EQ(c.next_u32(), expected);
  // The 1001st output of (42, 54), through advance().
  Pcg32 d(42, 54);
  d.advance(1000);
  EXPECT_EQ(d.next_u32(), 0xefebeab3u);
}

TEST(Pcg32, AdvanceEqualsRepeatedCalls) {
  for (int64_t n : {0, 1, 2, 3, 17, 1000, 65536, 100003}) {
    Pcg32 stepped(7, 11), jumped(7, 11);
    for (int64_t i = 0; i < n; ++i) stepped.next_u32();
    jumped.advance(n);
    EXPECT_EQ(jumped, stepped) << "n = " << n;
    EXPECT_EQ(jumped.next_u32(), stepped.next_u32());
  }
  // Backwards, and a huge jump that wraps round the period.
  Pcg32 r(3, 5), start(3, 5);
  for (int i = 0; i < 12345; ++i) r.next_u32();
  r.advance(-12345);
  EXPECT_EQ(r, start);
  Pcg32 far(3, 5);
  far.advance(int64_t{1} << 62);
  far.advance(-(int64_t{1} << 62));
  EXPECT_EQ(far, start);
}

TEST(Pcg32, StreamsDiffer) {
  Pcg32 a(1, 1), b(1, 2), c(2, 1);
  int same_ab = 0, same_ac = 0;
  for (int i = 0; i < 1000; ++i) {
    uint32_t x = a.next_u32(), y = b.next_u32(), z = c.next_u32();
    same_ab += x == y;
    same_ac += x == z;
  }
  EXPECT_LE(same_ab, 1);
  EXPECT_LE(same_ac, 1);
  // set_stream derives the seed from the stream deterministically.
  Pcg32 s, t;
  s.set_stream(99);
  t.set_sequence(mix_bits(99), 99);
  EXPECT_EQ(s, t);
}

TEST(Pcg32, FloatsAreInUnitIntervalAndNeverOne) {
  // The largest possible output: all 24 kept bits set is exactly kOneMinusEpsilon.
  EXPECT_EQ(static_cast<float>(0xffffffffu >> 8) * 0x1p-24f, kOneMinusEpsilon);
  EXPECT_LT(kOneMinusEpsilon, 1.f);
  Pcg32 rng(5, 6);
  float lo = 1, hi = 0;
  double dlo = 1, dhi = 0, sum = 0;
  constexpr int kN = 1000000;
  for (int i = 0; i < kN; ++i) {
    float f = rng.next_float();
    ASSERT_GE(f, 0.f);
    ASSERT_LT(f, 1.f);
    lo = std::min(lo, f);
    hi = std::max(hi, f);
    sum += f;
    double d = rng.next_double();
    ASSERT_GE(d, 0.0);
    ASSERT_LT(d, 1.0);
    dlo = std::min(dlo, d);
    dhi = std::max(dhi, d);
  }
  EXPECT_LT(lo, 1e-5f);
  EXPECT_GT(hi, 1 - 1e-5f);
  EXPECT_LT(dlo, 1e-5);
  EXPECT_GT(dhi, 1 - 1e-5);
  // Mean 1/2 with standard error sqrt(1/12 / kN) = 2.9e-4; 6 standard errors (false-failure
  // rate ~2e-9).
  EXPECT_NEAR(sum / kN, 0.5, 6 * 2.9e-4);
}

TEST(Pcg32, UniformU32StaysBelowBoundAndHitsEveryValue) {
  Pcg32 rng(8, 9);
  EXPECT_EQ(rng.uniform_u32(1), 0u);
  for (uint32_t bound : {2u, 3u, 7u, 10u, 100u}) {
    std::set<uint32_t> seen;
    for (int i = 0; i < 20000; ++i) {
      uint32_t v = rng.uniform_u32(bound);
      ASSERT_LT(v, bound);
      seen.insert(v);
    }
    // Each value has probability >= 1/100 per draw: missing one in 20000 draws has
    // probability < 100 * 0.99^20000 ~ 1e-85.
    EXPECT_EQ(seen.size(), bound);
  }
  // A bound just above 2^31 rejects almost half the raw draws; results stay below it.
  const uint32_t big = (1u << 31) + 1;
  int upper_half = 0;
  for (int i = 0; i < 10000; ++i) {
    uint32_t v = rng.uniform_u32(big);
    ASSERT_LT(v, big);
    upper_half += v >= big / 2;
  }
  // Binomial(10000, ~1/2): 4 standard deviations are 200 (false-failure rate ~6e-5).
  EXPECT_NEAR(upper_half, 5000, 200);
  NR_EXPECT_THROW_MSG(rng.uniform_u32(0), InternalError, "bound > 0u");
}

TEST(Hash, DeterministicAndOrderSensitive) {
  static_assert(hash(1, 2) == hash(1, 2));
  EXPECT_NE(hash(1, 2), hash(2, 1));
  EXPECT_NE(hash(1), hash(1, 0));
  EXPECT_NE(hash(0), hash(0, 0));
  // Integer types of different widths hash alike, so call sites need not match types.
  EXPECT_EQ(hash(int{-3}, uint64_t{7}), hash(int64_t{-3}, 7u));
  EXPECT_EQ(hash(Vec2i(4, -5), 9), hash(4, -5, 9));
  // Neighbouring pixels and seeds all get distinct streams.
  std::set<uint64_t> values;
  for (int x = 0; x < 64; ++x)
    for (int y = 0; y < 64; ++y)
      for (int s = 0; s < 4; ++s) values.insert(hash(Vec2i(x, y), s));
  EXPECT_EQ(values.size(), 64u * 64u * 4u);
}

TEST(Hash, MixBitsAvalanches) {
  // Flipping one input bit flips each output bit with probability ~1/2: the mean number of
  // flipped bits over 64 x 1000 trials is 32 with standard error sqrt(16 / 64000) = 0.016.
  Pcg32 rng(1, 2);
  double total = 0;
  int trials = 0;
  for (int t = 0; t < 1000; ++t) {
    uint64_t v = (uint64_t{rng.next_u32()} << 32) | rng.next_u32();
    for (int bit = 0; bit < 64; ++bit) {
      total += std::popcount(mix_bits(v) ^ mix_bits(v ^ (uint64_t{1} << bit)));
      ++trials;
    }
  }
  EXPECT_NEAR(total / trials, 32.0, 0.1);
}

}  // namespace
}  // namespace nrlab
