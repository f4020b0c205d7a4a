// One thread setting for the whole process. set_num_threads() sizes nrlab's own pool and calls
// the hooks other subsystems register (Embree's device, LibTorch/OpenMP, OpenBLAS), so the
// 2-core machine is never oversubscribed by pools that do not know about each other.
#pragma once

#include <cstdint>
#include <functional>
#include <string>

namespace nrlab {

/// Number of hardware threads (at least 1).
int hardware_threads();
/// Threads nrlab uses for parallel loops (at least 1).
int num_threads();
/// 0 means all hardware threads. Calls every registered hook with the resolved count.
void set_num_threads(int n);
/// `hook(n)` is called now with the current count and on every later set_num_threads().
void add_thread_count_hook(const std::string& name, std::function<void(int)> hook);

/// Runs body(begin, end, thread_index) over [0, n) in chunks of at most `grain` items on
/// num_threads() threads (the calling thread is one of them). Chunks are handed out
/// dynamically; thread_index is in [0, num_threads()) and stable within a chunk, for per-thread
/// scratch buffers. Results must not depend on which thread runs which chunk (use per-item
/// RNG streams). A nested call runs serially. The first exception thrown by `body` stops
/// the loop and is rethrown to the caller.
void parallel_for(int64_t n, int64_t grain,
                  const std::function<void(int64_t begin, int64_t end, int thread_index)>& body);

}  // namespace nrlab
