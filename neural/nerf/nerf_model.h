// The NeRF model (instant-ngp's): a position encoding (the hash grid) and a density MLP give
// the density (truncated exponential of the first output) and geometry features (all 16
// outputs); a direction encoding (spherical harmonics) of the view direction and those
// features give the colour through a second MLP (sigmoid).
#pragma once

#include <memory>
#include <string>
#include <utility>

#include <torch/torch.h>

#include "core/base/format.h"
#include "neural/encoding/encoding.h"
#include "neural/network/activation.h"
#include "neural/network/mlp.h"

namespace nrlab::neural {

/// Density and colour fields: positions in [0, 1]^3 (the scene box), unit directions.
class NerfModel : public torch::nn::Module {
 public:
  /// Geometry features per sample: the density network's outputs.
  static constexpr int kGeometryFeatures = 16;

  NerfModel(EncodingPtr position, std::shared_ptr<Mlp> density, EncodingPtr direction,
            std::shared_ptr<Mlp> color)
      : m_position(register_module("position_encoding", std::move(position))),
        m_density(register_module("density_network", std::move(density))),
        m_direction(register_module("direction_encoding", std::move(direction))),
        m_color(register_module("color_network", std::move(color))) {}

  /// x: [N, 3] float32 in [0, 1]^3 -> sigma [N] after the truncated exponential, and the
  /// geometry features [N, kGeometryFeatures].
  std::pair<torch::Tensor, torch::Tensor> density(const torch::Tensor& x) {
    return density_from(m_position->forward(x));
  }
  /// The position encoding of x ([N, 3] in [0, 1]^3): the density network's input.
  torch::Tensor encode_position(const torch::Tensor& x) { return m_position->forward(x); }
  /// density() for positions whose encoding is known (encode_position(x) without gradients):
  /// the same values, with gradients to the encoding's parameters, without encoding again.
  std::pair<torch::Tensor, torch::Tensor> density_known(const torch::Tensor& x, const torch::Tensor& encoded) {
    return density_from(m_position->forward_known(x, encoded));
  }
  /// sigma and geometry features from the position encoding.
  std::pair<torch::Tensor, torch::Tensor> density_from(const torch::Tensor& encoded) {
    torch::Tensor h = m_density->forward(encoded);
    return {ActivationFn{Activation::TruncExp}(h.select(1, 0)), h};
  }
  /// geometry: [N, kGeometryFeatures]; dirs: [N, 3] unit world-space view directions ->
  /// [N, 3] colours in (0, 1).
  torch::Tensor color(const torch::Tensor& geometry, const torch::Tensor& dirs) {
    return color_from(torch::cat({geometry, encode_direction(dirs)}, 1));
  }
  /// The direction encoding of unit directions, [N, 3] -> [N, direction_dims()]. It takes them
  /// as they are (spherical harmonics are the basis on the unit sphere; tcnn's [0, 1] remap
  /// is not ours).
  torch::Tensor encode_direction(const torch::Tensor& dirs) { return m_direction->forward(dirs); }
  int64_t direction_dims() const { return m_direction->out_dim(); }
  /// color() from the colour network's input: rows [geometry | encode_direction(dirs)].
  torch::Tensor color_from(const torch::Tensor& input) {
    return torch::sigmoid(m_color->forward(input));
  }
  Encoding& position_encoding() { return *m_position; }
  std::string to_string() const {
    return format("{}, density {}, direction {}, color {}", m_position->to_string(),
                  m_density->to_string(), m_direction->to_string(), m_color->to_string());
  }

 private:
  EncodingPtr m_position;
  std::shared_ptr<Mlp> m_density;
  EncodingPtr m_direction;
  std::shared_ptr<Mlp> m_color;
};

}  // namespace nrlab::neural
