// PCG32 (O'Neill 2014, "PCG: A Family of Simple Fast Space-Efficient Statistically Good
// Algorithms for Random Number Generation"): a 64-bit LCG whose state is output through the
// XSH-RR permutation (xorshift high bits, random rotation). 2^63 selectable streams, each of
// period 2^64, and O(log n) jump-ahead, which is what makes per-pixel-sample streams cheap:
// the independent sampler selects stream hash(pixel, seed) and jumps to sample_index * 65536.
#pragma once

#include <cstdint>

#include "core/base/check.h"
#include "core/base/format.h"
#include "core/math/common.h"
#include "core/sampling/hash.h"

namespace nrlab {

class Pcg32 {
 public:
  /// O'Neill's default state and stream, so a default-constructed generator is usable.
  static constexpr uint64_t kDefaultSeed = 0x853c49e6748fea9bull;
  static constexpr uint64_t kDefaultStream = 0xda3e39cb94b95bdbull;

  Pcg32() : Pcg32(kDefaultSeed, kDefaultStream) {}
  /// The generator for `seed` (initial state) on stream `stream` (only its low 63 bits matter).
  /// Pcg32(42, 54) reproduces O'Neill's pcg32-demo output.
  Pcg32(uint64_t seed, uint64_t stream) { set_sequence(seed, stream); }

  /// Restarts on stream `stream` with initial state `seed` (the reference pcg32_srandom_r).
  void set_sequence(uint64_t seed, uint64_t stream) {
    m_state = 0;
    m_inc = (stream << 1) | 1;  // the LCG increment must be odd
    next_u32();
    m_state += seed;
    next_u32();
  }
  /// Restarts on stream `stream` with an initial state derived from it.
  void set_stream(uint64_t stream) { set_sequence(mix_bits(stream), stream); }

  /// A uniformly distributed 32-bit integer.
  uint32_t next_u32() {
    uint64_t old = m_state;
    m_state = old * kMultiplier + m_inc;
    auto xorshifted = static_cast<uint32_t>(((old >> 18) ^ old) >> 27);
    auto rot = static_cast<uint32_t>(old >> 59);
    return (xorshifted >> rot) | (xorshifted << ((32 - rot) & 31));
  }

  /// Uniform in [0, 1): the top 24 bits of next_u32() times 2^-24, so the largest value is
  /// 1 - 2^-24 (kOneMinusEpsilon) and exactly 1 is impossible.
  float next_float() { return static_cast<float>(next_u32() >> 8) * 0x1p-24f; }

  /// Uniform in [0, 1) with 53 random bits (two draws; the first gives the high bits).
  double next_double() {
    uint64_t hi = next_u32();
    uint64_t lo = next_u32();
    return static_cast<double>(((hi << 32) | lo) >> 11) * 0x1p-53;
  }

  /// Uniform integer in [0, bound), without modulo bias: draws below 2^32 mod bound are
  /// rejected so every residue is equally likely (at most one retry in expectation).
  uint32_t uniform_u32(uint32_t bound) {
    NR_CHECK(bound, >, 0u);
    uint32_t threshold = (0u - bound) % bound;  // == 2^32 mod bound
    for (;;) {
      uint32_t r = next_u32();
      if (r >= threshold) return r % bound;
    }
  }

  /// Moves the state `delta` steps forward (backward if negative) in O(log |delta|): the LCG
  /// x -> a x + c composed with itself n times is x -> a^n x + c (a^n - 1) / (a - 1), built
  /// up by repeated squaring (Brown 1994, "Random number generation with arbitrary strides").
  void advance(int64_t delta) {
    uint64_t cur_mult = kMultiplier, cur_plus = m_inc;
    uint64_t acc_mult = 1, acc_plus = 0;
    // A negative step is the same as 2^64 - |delta| steps forward (the period is 2^64).
    auto n = static_cast<uint64_t>(delta);
    while (n > 0) {
      if (n & 1) {
        acc_mult *= cur_mult;
        acc_plus = acc_plus * cur_mult + cur_plus;
      }
      cur_plus = (cur_mult + 1) * cur_plus;
      cur_mult *= cur_mult;
      n >>= 1;
    }
    m_state = acc_mult * m_state + acc_plus;
  }

  bool operator==(const Pcg32& o) const { return m_state == o.m_state && m_inc == o.m_inc; }
  std::string to_string() const { return format("Pcg32[state={:x}, inc={:x}]", m_state, m_inc); }

 private:
  static constexpr uint64_t kMultiplier = 0x5851f42d4c957f2dull;
  uint64_t m_state = 0;
  uint64_t m_inc = 1;
};

}  // namespace nrlab
