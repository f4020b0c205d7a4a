// Integer hashing for deriving random streams and scramble seeds.
//
// Rendering results must never depend on the thread count or on the order in which pixels are
// processed, so every random decision is keyed by what it is about: hash(pixel, seed) selects a
// PCG32 stream, hash(pixel, dimension, seed) a scramble seed. The mixer is the 64-bit finalizer
// of MurmurHash3 (Appleby): a bijection of uint64 with full avalanche.
#pragma once

#include <cstdint>
#include <type_traits>

#include "core/math/vector.h"

namespace nrlab {

/// MurmurHash3's fmix64: a bijective 64-bit mixer (each input bit flips each output bit with
/// probability ~1/2).
constexpr uint64_t mix_bits(uint64_t v) {
  v ^= v >> 33;
  v *= 0xff51afd7ed558ccdull;
  v ^= v >> 33;
  v *= 0xc4ceb9fe1a85ec53ull;
  v ^= v >> 33;
  return v;
}

namespace detail {

/// Folds one more 64-bit word into a running hash. Multiplying the word by an odd constant
/// before the xor keeps small consecutive integers (pixels, dimensions) far apart, and mixing
/// after every word makes the result depend on the order of the words.
constexpr uint64_t hash_combine(uint64_t h, uint64_t word) {
  return mix_bits(h ^ (word * 0x9e3779b97f4a7c15ull + 0x632be59bd9b4e019ull));
}

template <class T>
constexpr uint64_t hash_fold(uint64_t h, const T& v) {
  if constexpr (std::is_same_v<T, Vec2i>) {
    return hash_combine(hash_combine(h, static_cast<uint64_t>(static_cast<int64_t>(v.x))),
                        static_cast<uint64_t>(static_cast<int64_t>(v.y)));
  } else {
    static_assert(std::is_integral_v<T> || std::is_enum_v<T>,
                  "nrlab::hash: arguments must be integers, enums or Vec2i");
    // Sign-extend so that -1 as int and as int64_t hash alike.
    if constexpr (std::is_signed_v<T>)
      return hash_combine(h, static_cast<uint64_t>(static_cast<int64_t>(v)));
    else
      return hash_combine(h, static_cast<uint64_t>(v));
  }
}

}  // namespace detail

/// A 64-bit hash of any number of integers (and Vec2i pixels), order-sensitive:
/// hash(pixel, dimension, seed). Deterministic across platforms and runs.
template <class... Ts>
constexpr uint64_t hash(const Ts&... values) {
  uint64_t h = 0x243f6a8885a308d3ull;  // arbitrary non-zero start (digits of pi)
  ((h = detail::hash_fold(h, values)), ...);
  return h;
}

}  // namespace nrlab
