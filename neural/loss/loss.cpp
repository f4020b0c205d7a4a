#include "neural/loss/loss.h"

#include "core/base/check.h"
#include "core/base/format.h"

namespace nrlab::neural {

LossRegistry& losses() {
  static LossRegistry registry("loss");
  return registry;
}

void register_builtin_losses(LossRegistry& r) {
  register_l2_loss(r);
  register_l1_loss(r);
  register_huber_loss(r);
  register_relative_l2_loss(r);
  register_relative_l2_luminance_loss(r);
  register_ssim_loss(r);
  register_sum_loss(r);
}

LossPtr create_loss(const Config& cfg) {
  const std::string type = cfg.require<std::string>("type");
  return losses().get(type, cfg.where("type"), cfg.path_of("type")).factory(cfg);
}

void check_loss_inputs(const torch::Tensor& prediction, const torch::Tensor& target,
                       std::string_view loss) {
  NR_CHECK_MSG(prediction.sizes() == target.sizes(),
               "{} loss: prediction has shape {} but target has shape {}", loss,
               format("{}", prediction.sizes()), format("{}", target.sizes()));
  NR_CHECK_MSG(prediction.is_floating_point() && target.is_floating_point(),
               "{} loss: prediction and target must be floating point", loss);
  NR_CHECK_MSG(prediction.numel() > 0, "{} loss: empty input", loss);
}

torch::Tensor eikonal_loss(const torch::Tensor& gradients) {
  NR_CHECK_MSG(gradients.dim() == 2 && gradients.size(1) == 3 && gradients.size(0) > 0,
               "eikonal_loss: gradients have shape {}, expected [N, 3]",
               format("{}", gradients.sizes()));
  // |g| through the squared norm with a tiny floor: sqrt's derivative at 0 is infinite. The
  // floor (1e-30, squared length) changes |g| only below 1e-15, far from |g| = 1.
  torch::Tensor length = torch::sqrt((gradients * gradients).sum(1).clamp_min(1e-30));
  return (length - 1.0).square().mean();
}

}  // namespace nrlab::neural
