// Process-wide LibTorch set-up, callable without including LibTorch's headers.
#pragma once

namespace nrlab::neural {

/// Registers LibTorch's version (for summary.json); makes set_num_threads() also size
/// OpenBLAS's pool and LibTorch's inter-op pool, and keeps LibTorch's intra-op pool at one
/// thread (its spinning OpenMP workers slow the other pools down: measured in interop.cpp);
/// keeps large LibTorch buffers mapped between steps (mallopt). Idempotent; the CLI and the
/// train job call it.
void init_runtime();

}  // namespace nrlab::neural
