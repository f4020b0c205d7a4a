// The 3D Gaussian splatting model (Kerbl et al. 2023): per Gaussian a position, log-scales, an
// unnormalized rotation quaternion, an opacity logit and SH colour coefficients (DC and bands
// 1..3 as two parameters: the original trains them at different rates). Values are stored
// before activation, as the standard .ply keeps them (gaussian_ply.h), so files convert
// without arithmetic. The row count changes during training (densify.h).
#pragma once

#include <string>
#include <vector>

#include <torch/torch.h>

#include "neural/gaussians/gaussian_ply.h"
#include "neural/gaussians/splat_camera.h"
#include "neural/optim/optimizer.h"

namespace nrlab::neural {

/// Initial points: positions [N, 3] world space and colours [N, 3] in [0, 1] (float32).
struct InitialPoints {
  torch::Tensor positions, colors;
};

class GaussianModel : public torch::nn::Module {
 public:
  /// Gaussians at `points`: scales from the mean distance to the 3 nearest neighbours (the
  /// original's initialization), identity rotations, opacity `initial_opacity`, constant SH
  /// colours (DC only).
  GaussianModel(const InitialPoints& points, double initial_opacity);
  /// The Gaussians of a .ply model (every SH band it has).
  explicit GaussianModel(const GaussianCloud& cloud);

  int64_t count() const { return m_means.size(0); }
  /// [N, 3] world space.
  const torch::Tensor& means() const { return m_means; }
  /// [N, 3] log scales.
  const torch::Tensor& log_scales() const { return m_log_scales; }
  /// [N, 4] w, x, y, z (unnormalized).
  const torch::Tensor& quats() const { return m_quats; }
  /// [N] opacity logits.
  const torch::Tensor& opacity_logits() const { return m_opacity_logits; }
  /// [N, 1, 3] SH DC coefficients.
  const torch::Tensor& sh_dc() const { return m_sh_dc; }
  /// [N, 15, 3] SH coefficients of bands 1..3 (coefficient-major, channel last).
  const torch::Tensor& sh_rest() const { return m_sh_rest; }

  /// The colours [N, 3] seen from `camera_position` with SH bands 0..degree.
  torch::Tensor colors(const std::array<double, 3>& camera_position, int degree) const;

  /// The optimizer's groups, one per parameter: means, scales, quats, opacities, sh_dc, sh_rest
  /// (the means' learning rate scaled by `scene_scale`, the original's spatial_lr_scale).
  std::vector<ParamGroup> parameter_groups(double scene_scale);
  /// The names of parameter_groups(), in order.
  static const std::vector<ParamGroupInfo>& group_infos();
  /// Every parameter, in the order of parameter_groups().
  std::vector<torch::Tensor> all_parameters() const;

  /// The model as a .ply cloud (values before activation) with SH degree `degree`.
  GaussianCloud to_cloud(int degree) const;
  std::string to_string() const;

 private:
  void register_all(torch::Tensor means, torch::Tensor log_scales, torch::Tensor quats,
                    torch::Tensor opacity_logits, torch::Tensor sh_dc, torch::Tensor sh_rest);

  torch::Tensor m_means, m_log_scales, m_quats, m_opacity_logits, m_sh_dc, m_sh_rest;
};

/// The mean distance from each of N points ([N, 3] float32) to its `k` nearest other points
/// (a uniform grid: about N log N work), [N] float32; 0 for a point with no other point.
torch::Tensor mean_neighbour_distance(const torch::Tensor& points, int k = 3);

}  // namespace nrlab::neural
