// Large buffers backed by transparent huge pages. On the development VMs a first touch of a
// 4 KiB page costs about 17 us (paravirtualised page faults): filling a fresh 54 MiB buffer took
// 240 ms, against 4.4 ms with 2 MiB pages (madvise(MADV_HUGEPAGE); THP is in `madvise` mode
// there). Hot paths that allocate large outputs every step (hash-grid gradients) use this.
#pragma once

#include <cstddef>
#include <memory>

namespace nrlab {

/// Buffers of at least this many bytes are huge-page backed; smaller ones use malloc.
inline constexpr size_t kHugePageMinBytes = size_t(1) << 20;

/// Uninitialised memory for `bytes` bytes, 64-byte aligned (2 MiB aligned and advised for
/// huge pages when bytes >= kHugePageMinBytes). Throws std::bad_alloc. Free with
/// huge_page_free(). The last few freed huge-page blocks (up to 4, 1 GiB) are kept and handed
/// out again for the same rounded size, so a buffer allocated every step (hash-grid
/// gradients) pays its page faults once.
void* huge_page_alloc(size_t bytes);
void huge_page_free(void* p) noexcept;

/// An owning, uninitialised array of `n` trivially constructible T in huge-page memory.
template <class T>
class HugePageArray {
 public:
  HugePageArray() = default;
  explicit HugePageArray(size_t n)
      : m_data(static_cast<T*>(huge_page_alloc(n * sizeof(T)))), m_size(n) {}
  T* data() { return m_data.get(); }
  const T* data() const { return m_data.get(); }
  size_t size() const { return m_size; }
  bool empty() const { return m_size == 0; }

 private:
  struct Free {
    void operator()(T* p) const noexcept { huge_page_free(p); }
  };
  std::unique_ptr<T, Free> m_data;
  size_t m_size = 0;
};

}  // namespace nrlab
