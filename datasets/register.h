// datasets/' part of the registration step (see core/register.h).
#pragma once

namespace nrlab::datasets {

/// Registers core's components (register_core()) and those of datasets/. Idempotent.
void register_datasets();

}  // namespace nrlab::datasets
