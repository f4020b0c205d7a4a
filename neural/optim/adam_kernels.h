// Adam's update loops on raw pointers, no LibTorch: compiled with -fno-math-errno so the
// square root vectorizes, and without multiply-add contraction (neural/CMakeLists.txt). The
// arithmetic is the textbook update with one rounding per operation, so the dense and the
// row-lazy loop give every updated element the same bits.
#pragma once

#include <cstdint>

namespace nrlab::neural {

/// One Adam step's constants: p -= lr * m / (sqrt(v) + epsilon) after
/// g += weight_decay * p, m = beta1 m + (1 - beta1) g, v = beta2 v + (1 - beta2) g^2 (lr and
/// epsilon carry the bias corrections).
struct AdamCoefficients {
  float lr = 0, beta1 = 0.9f, beta2 = 0.99f, epsilon = 1e-15f, weight_decay = 0;
};

/// Updates elements [begin, end).
void adam_update(float* param, const float* grad, float* m, float* v, int64_t begin, int64_t end,
                 const AdamCoefficients& c);

/// Row-lazy update of rows [row_begin, row_end), `row` elements each: a row whose gradient is
/// zero everywhere (a grid entry no sample touched) keeps its value and moments.
void adam_update_rows(float* param, const float* grad, float* m, float* v, int64_t row_begin,
                      int64_t row_end, int64_t row, const AdamCoefficients& c);

}  // namespace nrlab::neural
