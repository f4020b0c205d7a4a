#include "neural/optim/adam_kernels.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <utility>

namespace nrlab::neural {

void adam_update(float* param, const float* grad, float* m, float* v, int64_t begin, int64_t end,
                 const AdamCoefficients& c) {
  const float b1 = c.beta1, b2 = c.beta2, lr = c.lr, eps = c.epsilon, wd = c.weight_decay;
  for (int64_t k = begin; k < end; ++k) {
    const float g = grad[k] + wd * param[k];
    m[k] = b1 * m[k] + (1.f - b1) * g;
    v[k] = b2 * v[k] + (1.f - b2) * g * g;
    param[k] -= lr * m[k] / (std::sqrt(v[k]) + eps);
  }
}

namespace {

// 16 floats: one AVX-512 register, two AVX2 or four SSE registers (GCC splits the operations).
typedef float V16 __attribute__((vector_size(64)));
typedef int32_t I16 __attribute__((vector_size(64)));

/// Lane i gets a's lane i ^ S.
template <int S, size_t... I>
I16 swap_lanes(I16 a, std::index_sequence<I...>) {
  return __builtin_shufflevector(a, a, static_cast<int>(I ^ S)...);
}

/// -1 in every lane whose row of R lanes (R a power of two up to 16, rows aligned to R lanes)
/// holds a nonzero value, else 0.
template <int R>
I16 touched_rows(V16 g) {
  I16 t = g != 0.f;
  if constexpr (R >= 2) t |= swap_lanes<1>(t, std::make_index_sequence<16>());
  if constexpr (R >= 4) t |= swap_lanes<2>(t, std::make_index_sequence<16>());
  if constexpr (R >= 8) t |= swap_lanes<4>(t, std::make_index_sequence<16>());
  if constexpr (R >= 16) t |= swap_lanes<8>(t, std::make_index_sequence<16>());
  return t;
}

/// Row-lazy update of rows of R elements (R divides 16), 16 elements per iteration: the same
/// arithmetic as adam_update(), lane by lane, with the old values kept in untouched rows.
/// Returns the first element it did not update (the tail of fewer than 16).
template <int R>
int64_t adam_update_rows16(float* param, const float* grad, float* m, float* v, int64_t begin,
                           int64_t end, const AdamCoefficients& c) {
  const float b1 = c.beta1, b2 = c.beta2, lr = c.lr, eps = c.epsilon, wd = c.weight_decay;
  int64_t k = begin;
  for (; k + 16 <= end; k += 16) {
    V16 g, p, mm, vv;
    std::memcpy(&g, grad + k, sizeof g);
    const I16 touched = touched_rows<R>(g);
    int32_t any = 0;
    for (int i = 0; i < 16; ++i) any |= touched[i];
    if (!any) continue;  // no row here was touched: nothing to read or write
    std::memcpy(&p, param + k, sizeof p);
    std::memcpy(&mm, m + k, sizeof mm);
    std::memcpy(&vv, v + k, sizeof vv);
    g = g + wd * p;
    const V16 mk = b1 * mm + (1.f - b1) * g;
    const V16 vk = b2 * vv + (1.f - b2) * g * g;
    V16 root;
    for (int i = 0; i < 16; ++i) root[i] = std::sqrt(vk[i]);
    const V16 pk = p - lr * mk / (root + eps);
    mm = touched ? mk : mm;
    vv = touched ? vk : vv;
    p = touched ? pk : p;
    std::memcpy(param + k, &p, sizeof p);
    std::memcpy(m + k, &mm, sizeof mm);
    std::memcpy(v + k, &vv, sizeof vv);
  }
  return k;
}

}  // namespace

void adam_update_rows(float* param, const float* grad, float* m, float* v, int64_t row_begin,
                      int64_t row_end, int64_t row, const AdamCoefficients& c) {
  // Rows that tile 16 lanes (1, 2, 4, 8, 16 elements: grid tables' feature counts): whole
  // vectors, the touched mask built from the gradient lanes; the tail goes through the loop
  // below. About 2.5x faster than that loop on an 11M-entry table.
  if (row <= 16 && 16 % row == 0) {
    const int64_t done = [&] {
      switch (row) {
        case 1: return adam_update_rows16<1>(param, grad, m, v, row_begin, row_end, c);
        case 2: return adam_update_rows16<2>(param, grad, m, v, row_begin * 2, row_end * 2, c) / 2;
        case 4: return adam_update_rows16<4>(param, grad, m, v, row_begin * 4, row_end * 4, c) / 4;
        case 8: return adam_update_rows16<8>(param, grad, m, v, row_begin * 8, row_end * 8, c) / 8;
        default: return adam_update_rows16<16>(param, grad, m, v, row_begin * 16, row_end * 16, c) / 16;
      }
    }();
    row_begin = done;
    if (row_begin >= row_end) return;
  }
  const float b1 = c.beta1, b2 = c.beta2, lr = c.lr, eps = c.epsilon, wd = c.weight_decay;
  // Chunks of up to kChunk elements: which rows were touched, then one branch-free pass that
  // updates every element and keeps the old values where its row was not touched.
  constexpr int64_t kChunk = 1024;
  const int64_t rows_per_chunk = std::max<int64_t>(1, kChunk / row);
  int32_t keep[kChunk];
  for (int64_t r0 = row_begin; r0 < row_end; r0 += rows_per_chunk) {
    const int64_t r1 = std::min(row_end, r0 + rows_per_chunk);
    const int64_t begin = r0 * row, end = r1 * row, n = end - begin;
    if (n > kChunk) {  // rows longer than a chunk: one at a time
      for (int64_t r = r0; r < r1; ++r) {
        bool touched = false;
        for (int64_t k = r * row; k < (r + 1) * row; ++k) touched |= grad[k] != 0.f;
        if (touched) adam_update(param, grad, m, v, r * row, (r + 1) * row, c);
      }
      continue;
    }
    int64_t touched_rows = 0;
    for (int64_t r = r0; r < r1; ++r) {
      bool touched = false;
      for (int64_t k = r * row; k < (r + 1) * row; ++k) touched |= grad[k] != 0.f;
      touched_rows += touched;
      for (int64_t j = 0; j < row; ++j) keep[(r - r0) * row + j] = !touched;
    }
    if (touched_rows == 0) continue;
    if (touched_rows == r1 - r0) {
      adam_update(param, grad, m, v, begin, end, c);
      continue;
    }
    float* p = param + begin;
    const float* gr = grad + begin;
    float* mm = m + begin;
    float* vv = v + begin;
    for (int64_t k = 0; k < n; ++k) {
      const float g = gr[k] + wd * p[k];
      const float mk = b1 * mm[k] + (1.f - b1) * g;
      const float vk = b2 * vv[k] + (1.f - b2) * g * g;
      const float pk = p[k] - lr * mk / (std::sqrt(vk) + eps);
      mm[k] = keep[k] ? mm[k] : mk;
      vv[k] = keep[k] ? vv[k] : vk;
      p[k] = keep[k] ? p[k] : pk;
    }
  }
}

}  // namespace nrlab::neural
