// Process-wide LibTorch set-up, callable without including LibTorch's headers.
#pragma once

namespace nrlab::neural {

/// Registers LibTorch's version (for summary.json) and makes set_num_threads() also size
/// LibTorch's intra-op and inter-op pools (LibTorch starts with one thread on this machine
/// otherwise). Idempotent; the CLI calls it before running any command.
void init_runtime();

}  // namespace nrlab::neural
