#include "neural/encoding/check_input.h"

#include "core/base/check.h"

namespace nrlab::neural {

void check_encoding_input(const torch::Tensor& x, int in_dims, std::string_view encoding) {
  NR_CHECK_MSG(x.dim() == 2 && x.size(1) == in_dims,
               "{} encoding: input has shape {}, expected [N, {}]", encoding,
               format("{}", x.sizes()), in_dims);
  NR_CHECK_MSG(x.scalar_type() == torch::kFloat32 || x.scalar_type() == torch::kFloat64,
               "{} encoding: input has dtype {}, expected float32 (or float64)", encoding,
               std::string(c10::toString(x.scalar_type())));
}

}  // namespace nrlab::neural
