// neural/'s part of the registration step (see core/register.h). No LibTorch header: the CLI
// and the tests' main() include it cheaply. A new method adds its files under neural/methods/
// (or its own folder) and one line in register.cpp.
#pragma once

#include <vector>

#include "core/base/registry.h"

namespace nrlab::neural {

/// Registers the components of core and datasets (register_datasets()) and neural/'s:
/// encodings, losses, optimizers and methods. Idempotent.
void register_neural();

/// The families neural/ owns (methods, encodings, losses, optimizers), as registered so far.
std::vector<ComponentFamily> neural_components();

}  // namespace nrlab::neural
