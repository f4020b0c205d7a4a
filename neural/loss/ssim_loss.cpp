// `ssim`: 1 - SSIM(prediction, target) for images [H, W, C] or [B, H, W, C] (channels last),
// SSIM as neural/loss/ssim.h (Wang et al. 2004; the same definition as the evaluation metric
// in core/image/metrics.h). 0 for identical images. Evaluated in float64, returned in the
// prediction's dtype.
#include "core/base/format.h"
#include "neural/loss/loss.h"
#include "neural/loss/ssim.h"

namespace nrlab::neural {
namespace {

class SsimLoss : public Loss {
 public:
  explicit SsimLoss(const SsimOptions& options) : m_options(options) {}
  torch::Tensor forward(const torch::Tensor& prediction, const torch::Tensor& target) override {
    check_loss_inputs(prediction, target, "ssim");
    return (1.0 - ssim(prediction, target, m_options)).to(prediction.scalar_type());
  }
  std::string to_string() const override { return "ssim(" + m_options.to_string() + ")"; }
  std::string input_shape() const override {
    return format("[B?, H, W, C] images with H, W >= {}", m_options.window);
  }

 private:
  SsimOptions m_options;
};

}  // namespace

void register_ssim_loss(LossRegistry& r) {
  r.add("ssim", "1 - SSIM on images (11x11 Gaussian window, sigma 1.5)", [](const Config& cfg) {
    SsimOptions o;
    o.window = cfg.get<int>("window", o.window);
    if (o.window < 1) cfg.fail("window", format("must be >= 1, got {}", o.window));
    o.sigma = cfg.get<double>("sigma", o.sigma);
    o.k1 = cfg.get<double>("k1", o.k1);
    o.k2 = cfg.get<double>("k2", o.k2);
    o.dynamic_range = cfg.get<double>("dynamic_range", o.dynamic_range);
    for (const auto& [key, v] :
         {std::pair{"sigma", o.sigma}, std::pair{"k1", o.k1}, std::pair{"k2", o.k2},
          std::pair{"dynamic_range", o.dynamic_range}})
      if (!(v > 0) || !std::isfinite(v))
        cfg.fail(key, format("must be positive and finite, got {}", v));
    return std::make_shared<SsimLoss>(o);
  });
}

}  // namespace nrlab::neural
