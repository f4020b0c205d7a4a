#include "neural/optim/ema.h"

#include "core/base/check.h"
#include "neural/optim/optimizer.h"

namespace nrlab::neural {

Ema::Ema(std::vector<torch::Tensor> params, double decay)
    : m_params(std::move(params)), m_decay(decay) {
  NR_CHECK_MSG(decay >= 0 && decay < 1, "EMA decay must be in [0, 1), got {}", decay);
  if (!enabled()) return;
  torch::NoGradGuard no_grad;
  for (const auto& p : m_params) m_shadow.push_back(p.detach().clone());
}

void Ema::update() {
  if (!enabled()) return;
  torch::NoGradGuard no_grad;
  for (size_t i = 0; i < m_params.size(); ++i)
    m_shadow[i].mul_(m_decay).add_(m_params[i].detach(), 1.0 - m_decay);
}

void Ema::remap_rows(const torch::Tensor& param, const std::vector<int64_t>& source) {
  if (!enabled()) return;
  torch::NoGradGuard no_grad;
  for (size_t i = 0; i < m_params.size(); ++i) {
    if (!m_params[i].is_same(param)) continue;
    torch::Tensor shadow = param.detach().clone();
    copy_kept_rows(shadow, m_shadow[i], source);
    m_shadow[i] = shadow;
  }
}

void Ema::swap() {
  if (!enabled()) return;
  torch::NoGradGuard no_grad;
  for (size_t i = 0; i < m_params.size(); ++i) {
    torch::Tensor tmp = m_params[i].detach().clone();
    m_params[i].detach().copy_(m_shadow[i]);
    m_shadow[i].copy_(tmp);
  }
}

}  // namespace nrlab::neural
