// The method registry without LibTorch's headers, for code that lists or looks up methods by
// name (the CLI's help texts, `nrlab info`) and must not pay for torch/torch.h.
#pragma once

#include <memory>

#include "core/base/registry.h"

namespace nrlab {
class Config;
}

namespace nrlab::neural {

class MethodOptions;

/// Factories read the whole train config (schema `train`): their own sections (data, model,
/// loss, eval) into the method's options, validated, without building anything.
using MethodRegistry = Registry<std::unique_ptr<MethodOptions>(const Config& cfg)>;

/// Every method, by the `method` key; filled by the registration step (register_neural()).
MethodRegistry& methods();

}  // namespace nrlab::neural
