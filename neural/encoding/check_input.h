// The input check every encoding runs at its boundary.
#pragma once

#include <string_view>

#include <torch/torch.h>

namespace nrlab::neural {

/// Checks that `x` is [N, in_dims] float32 (float64 is accepted too, for reference and
/// finite-difference checks; the output then is float64 as well). InternalError naming the
/// encoding otherwise: a caller passing the wrong shape is a bug, not a user mistake.
void check_encoding_input(const torch::Tensor& x, int in_dims, std::string_view encoding);

}  // namespace nrlab::neural
