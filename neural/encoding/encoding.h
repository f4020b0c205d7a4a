// Input encodings (tiny-cuda-nn's Encoding, nerfstudio's field_components/encodings.py): a
// module mapping [N, in_dims] float32 inputs to [N, out_dim()] float32 features. Every method
// builds its encodings through create_encoding(), so one implementation serves NeRF, SDF,
// NRC, NIV and image fitting; an encoding's out_dim() sizes the network that follows it.
#pragma once

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <torch/torch.h>

#include "core/base/registry.h"
#include "core/config/config.h"

namespace nrlab::neural {

class Encoding : public torch::nn::Module {
 public:
  /// Dimension of the input points.
  virtual int in_dims() const = 0;
  /// Number of output features per point.
  virtual int out_dim() const = 0;
  /// x: [N, in_dims()] float32 (CPU) -> [N, out_dim()] float32; differentiable with respect to
  /// x and to the encoding's parameters (if any).
  virtual torch::Tensor forward(const torch::Tensor& x) = 0;
  /// forward(x) when its value is already known (forward(x) computed without gradients, e.g.
  /// by a pass that decides which samples matter): `value` joins the graph as forward(x)
  /// would, so backward reaches x and the parameters. Encodings that can skip the second
  /// computation (the hash grid) do; the default computes forward(x) again.
  virtual torch::Tensor forward_known(const torch::Tensor& x, const torch::Tensor& value) {
    (void)value;
    return forward(x);
  }
  /// One line: the type and its hyperparameters ("hashgrid(L=16, F=2, T=2^19, ...)").
  virtual std::string to_string() const = 0;
  /// Parameters that are grid tables: optimizers skip L2 regularization for them and may
  /// update them sparsely (rows with zero gradient stay put). Default: none.
  virtual std::vector<torch::Tensor> grid_parameters() { return {}; }
  /// The range of inputs the encoding is designed for, per dimension (documentation and
  /// checks): e.g. [0, 1] for grids, unbounded for frequency encodings.
  virtual std::string input_domain() const { return "any real"; }
};

using EncodingPtr = std::shared_ptr<Encoding>;

/// An encoding config read and validated but not built (options apart from objects): calling
/// it builds the module, e.g. allocates and initializes a hash grid's table. Reading a config
/// (checking a sweep's runs) never builds.
using EncodingBuilder = std::function<EncodingPtr()>;

/// Factories read the encoding's config map (its `type` key already read) for the input
/// dimension given by the caller and return the builder.
using EncodingRegistry = Registry<EncodingBuilder(const Config& cfg, int in_dims)>;

/// Every encoding, by `type` name; filled by the registration step (register_neural()).
EncodingRegistry& encodings();
/// Adds every encoding of neural/encoding/ to `r`.
void register_builtin_encodings(EncodingRegistry& r);

/// Reads and validates the encoding described by `cfg` (a map with `type` and that type's keys)
/// for inputs of `in_dims` dimensions. ConfigError (file:line) for an unknown type or a bad
/// value.
EncodingBuilder read_encoding(const Config& cfg, int in_dims);
/// read_encoding(), then builds it.
EncodingPtr create_encoding(const Config& cfg, int in_dims);

// Registration, one function per file (called by register_builtin_encodings()).
void register_identity_encoding(EncodingRegistry& r);
void register_frequency_encoding(EncodingRegistry& r);
void register_spherical_harmonics_encoding(EncodingRegistry& r);
void register_oneblob_encoding(EncodingRegistry& r);
void register_triangle_wave_encoding(EncodingRegistry& r);
void register_composite_encoding(EncodingRegistry& r);
void register_contraction_encoding(EncodingRegistry& r);
void register_hashgrid_encoding(EncodingRegistry& r);

}  // namespace nrlab::neural
