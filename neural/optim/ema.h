// Exponential moving average of parameters for evaluation (tiny-cuda-nn's EMA option,
// Polyak averaging): shadow = decay * shadow + (1 - decay) * parameter after every step.
// Evaluation swaps the averages in and restores the trained values afterwards.
#pragma once

#include <string>
#include <vector>

#include <torch/torch.h>

namespace nrlab::neural {

class Ema {
 public:
  /// `decay` in [0, 1); 0 disables the average. The shadow starts as a copy of `params`.
  Ema(std::vector<torch::Tensor> params, double decay);

  bool enabled() const { return m_decay > 0; }
  /// Updates the shadow copies from the current parameters.
  void update();
  /// Swaps parameters and shadows (call twice to restore). Used around evaluation.
  void swap();
  /// Follows a parameter whose rows changed (it is resized already): kept rows keep their
  /// averages (`source[i]` >= 0: old row), new rows (-1) start at the parameter's value.
  void remap_rows(const torch::Tensor& param, const std::vector<int64_t>& source);
  /// The parameters averaged (the same tensors the model trains).
  const std::vector<torch::Tensor>& params() const { return m_params; }
  /// The shadows, for checkpoints.
  const std::vector<torch::Tensor>& shadows() const { return m_shadow; }
  std::vector<torch::Tensor>& shadows() { return m_shadow; }
  double decay() const { return m_decay; }

 private:
  std::vector<torch::Tensor> m_params;
  std::vector<torch::Tensor> m_shadow;
  double m_decay;
};

/// RAII: parameters replaced by their averages for the lifetime of the guard (no-op when the
/// EMA is disabled).
class EmaScope {
 public:
  explicit EmaScope(Ema* ema) : m_ema(ema && ema->enabled() ? ema : nullptr) {
    if (m_ema) m_ema->swap();
  }
  ~EmaScope() {
    if (m_ema) m_ema->swap();
  }
  EmaScope(const EmaScope&) = delete;
  EmaScope& operator=(const EmaScope&) = delete;

 private:
  Ema* m_ema;
};

}  // namespace nrlab::neural
