// `nrlab bench hashgrid`: samples/s of the fused hash-grid encoding (neural/encoding/hashgrid)
// for forward, backward and forward + backward, against the plain-LibTorch reference
// (hashgrid_reference.h) measured in the same run, with 1 and 2 threads, at two table sizes.
// Prints the ratio fused / reference and the 2-thread scaling, and the fused forward of each
// code path (generic loop, portable specialized loops, AVX-512 kernel) side by side.
#pragma once

#include <cstdint>
#include <vector>

namespace nrlab {

struct HashGridBenchOptions {
  std::vector<int> log2_table_sizes = {15, 19};  ///< T = 2^this per level
  int n_levels = 16, n_features = 2, n_dims = 3;
  int64_t batch = int64_t(1) << 18;            ///< points per fused pass
  int64_t reference_batch = int64_t(1) << 16;  ///< points per reference pass (it is slow)
  int repetitions = 5;                         ///< timed fused passes (best reported)
  int reference_repetitions = 2;               ///< timed reference passes
  std::vector<int> thread_counts = {1, 2};
};

/// Runs every measurement and prints the tables to stdout. Returns 0 (the exit code).
int run_hashgrid_bench(const HashGridBenchOptions& options);

}  // namespace nrlab
