#include "neural/optim/adam_kernels.h"

#include <algorithm>
#include <cmath>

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

void adam_update_rows(float* param, const float* grad, float* m, float* v, int64_t row_begin,
                      int64_t row_end, int64_t row, const AdamCoefficients& c) {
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
