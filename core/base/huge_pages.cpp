#include "core/base/huge_pages.h"

#include <cstdlib>
#include <mutex>
#include <new>
#include <unordered_map>
#include <vector>

#include <sys/mman.h>

namespace nrlab {

namespace {

constexpr size_t kHugePage = size_t(2) << 20;
/// Freed huge-page blocks kept for reuse: a buffer allocated and freed every step (a hash
/// grid's table gradient) then costs its page faults once, not every step.
constexpr size_t kCachedBlocks = 4;
constexpr size_t kCachedBytes = size_t(1) << 30;

struct BlockCache {
  std::mutex mutex;
  std::unordered_map<void*, size_t> live;        ///< huge-page blocks in use, by address
  std::vector<std::pair<void*, size_t>> free;    ///< freed blocks, oldest first
  size_t free_bytes = 0;
};

BlockCache& cache() {
  static BlockCache* c = new BlockCache;  // never destroyed: frees may run at exit
  return *c;
}

}  // namespace

void* huge_page_alloc(size_t bytes) {
  if (bytes < kHugePageMinBytes) {
    void* p = std::aligned_alloc(64, (bytes + 63) / 64 * 64 + (bytes == 0 ? 64 : 0));
    if (!p) throw std::bad_alloc();
    return p;
  }
  const size_t rounded = (bytes + kHugePage - 1) / kHugePage * kHugePage;
  BlockCache& c = cache();
  {
    std::lock_guard<std::mutex> lock(c.mutex);
    for (size_t i = c.free.size(); i-- > 0;)
      if (c.free[i].second == rounded) {
        void* p = c.free[i].first;
        c.free.erase(c.free.begin() + static_cast<std::ptrdiff_t>(i));
        c.free_bytes -= rounded;
        c.live.emplace(p, rounded);
        return p;
      }
  }
  void* p = std::aligned_alloc(kHugePage, rounded);
  if (!p) throw std::bad_alloc();
  // Advice only: without THP the memory is ordinary pages.
  madvise(p, rounded, MADV_HUGEPAGE);
  std::lock_guard<std::mutex> lock(c.mutex);
  c.live.emplace(p, rounded);
  return p;
}

void huge_page_free(void* p) noexcept {
  if (!p) return;
  BlockCache& c = cache();
  std::vector<void*> release;
  {
    std::lock_guard<std::mutex> lock(c.mutex);
    auto it = c.live.find(p);
    if (it == c.live.end()) {
      std::free(p);  // a small block
      return;
    }
    const size_t bytes = it->second;
    c.live.erase(it);
    c.free.emplace_back(p, bytes);
    c.free_bytes += bytes;
    while (c.free.size() > kCachedBlocks || c.free_bytes > kCachedBytes) {
      release.push_back(c.free.front().first);
      c.free_bytes -= c.free.front().second;
      c.free.erase(c.free.begin());
    }
  }
  for (void* q : release) std::free(q);
}

}  // namespace nrlab
