// `type: hashgrid`: the multiresolution hash encoding of instant-ngp (Mueller et al. 2022),
// with tiny-cuda-nn's conventions (see hashgrid_kernels.h for the exact arithmetic and what
// happens to inputs outside [0, 1]). The table is one parameter, [n_entries, F] float32, all
// levels one after the other; forward and backward run the fused loops of hashgrid_kernels.cpp
// through a torch::autograd::Function. hashgrid_reference.h has the same encoding from plain
// LibTorch ops, for tests and as the benchmark's baseline.
#pragma once

#include <cstdint>
#include <optional>
#include <string>

#include <torch/torch.h>

#include "neural/encoding/encoding.h"
#include "neural/encoding/hashgrid_kernels.h"

namespace nrlab::neural {

/// Hyperparameters of a hash grid (the keys of `type: hashgrid`, configs/README.md).
struct HashGridConfig {
  int n_levels = 16;             ///< L, in [1, 32]
  int n_features_per_level = 2;  ///< F: 1, 2, 4 or 8
  int log2_hashmap_size = 19;    ///< T = 2^this: most table entries per level, in [4, 28]
  int base_resolution = 16;      ///< N_min: coarsest resolution, >= 2
  float per_level_scale = 2.0f;  ///< b: resolution growth per level, >= 1
  /// N_max: when given (instead of per_level_scale), b = exp(log(N_max / N_min) / (L - 1)).
  std::optional<float> finest_resolution;
  HashGridInterpolation interpolation = HashGridInterpolation::Linear;
  float init_scale = 1e-4f;  ///< table starts uniform in [-init_scale, init_scale]
  uint64_t seed = 0;         ///< of the table's initialisation (PCG32)

  /// Reads and validates the keys; ConfigError (file:line) for a bad or conflicting value.
  static HashGridConfig from_config(const Config& cfg);
  /// The grid's layout for `n_dims`-dimensional inputs.
  HashGridLayout layout(int n_dims) const;
};

/// Holds a layout for autograd's saved data (an IValue capsule), shared by module and graph.
struct HashGridLayoutHolder : torch::CustomClassHolder {
  explicit HashGridLayoutHolder(HashGridLayout l) : layout(std::move(l)) {}
  HashGridLayout layout;
};

/// The fused encoding as a differentiable op. x: [N, D] float32 or float64 (CPU);
/// table: [layout.n_entries, F] of the same dtype. Returns [N, L * F], level-major.
/// Differentiable with respect to x (when it requires grad) and table; backward with
/// create_graph = true (second derivatives) throws.
torch::Tensor hashgrid_encode(const c10::intrusive_ptr<HashGridLayoutHolder>& layout,
                              const torch::Tensor& x, const torch::Tensor& table);

class HashGridEncoding : public Encoding {
 public:
  /// A grid for `in_dims`-dimensional inputs (1 to 7), its table initialised from config.seed.
  HashGridEncoding(const HashGridConfig& config, int in_dims);

  /// Dimension of the input points.
  int in_dims() const override { return m_layout->layout.n_dims; }
  /// L * F.
  int out_dim() const override { return m_layout->layout.out_dim(); }
  /// x: [N, in_dims()] float32 (CPU) -> [N, L * F] float32, level 0's F features first.
  torch::Tensor forward(const torch::Tensor& x) override;
  /// The known value joins the graph without a second forward pass (see Encoding).
  torch::Tensor forward_known(const torch::Tensor& x, const torch::Tensor& value) override;
  /// "hashgrid(D=3, L=16, F=2, T=2^19, N_min=16, b=2, N_max=524288, linear, ...)".
  std::string to_string() const override;
  /// The table: [n_entries, F].
  std::vector<torch::Tensor> grid_parameters() override { return {m_table}; }
  /// "[0, 1]" with a note on what happens outside.
  std::string input_domain() const override;

  /// The layout (levels, sizes, offsets) the kernels use.
  const HashGridLayout& layout() const { return m_layout->layout; }
  /// The shared holder of the layout (for hashgrid_encode and the reference).
  const c10::intrusive_ptr<HashGridLayoutHolder>& layout_holder() const { return m_layout; }
  const HashGridConfig& config() const { return m_config; }
  /// The table parameter: [n_entries, F] float32.
  const torch::Tensor& table() const { return m_table; }

 private:
  HashGridConfig m_config;
  c10::intrusive_ptr<HashGridLayoutHolder> m_layout;
  torch::Tensor m_table;
};

}  // namespace nrlab::neural
