#include "core/base/huge_pages.h"

#include <cstdlib>
#include <new>

#include <sys/mman.h>

namespace nrlab {

namespace {
constexpr size_t kHugePage = size_t(2) << 20;
}

void* huge_page_alloc(size_t bytes) {
  if (bytes < kHugePageMinBytes) {
    void* p = std::aligned_alloc(64, (bytes + 63) / 64 * 64 + (bytes == 0 ? 64 : 0));
    if (!p) throw std::bad_alloc();
    return p;
  }
  const size_t rounded = (bytes + kHugePage - 1) / kHugePage * kHugePage;
  void* p = std::aligned_alloc(kHugePage, rounded);
  if (!p) throw std::bad_alloc();
  // Advice only: without THP the memory is ordinary pages.
  madvise(p, rounded, MADV_HUGEPAGE);
  return p;
}

void huge_page_free(void* p) noexcept {
  std::free(p);
}

}  // namespace nrlab
