#include "neural/interop.h"

#include <dlfcn.h>
#include <malloc.h>

#include <algorithm>
#include <cstring>
#include <mutex>

#include "core/base/check.h"
#include "core/base/huge_pages.h"
#include "core/base/parallel.h"
#include "core/base/strings.h"
#include "core/base/version.h"

namespace nrlab::neural {

torch::Tensor image_to_tensor(const Image& image) {
  auto t = torch::empty({image.height(), image.width(), image.channels()}, torch::kFloat32);
  std::memcpy(t.data_ptr<float>(), image.data(), image.values().size() * sizeof(float));
  return t;
}

Image tensor_to_image(const torch::Tensor& tensor) {
  torch::Tensor t = tensor.detach().to(torch::kCPU, torch::kFloat32).contiguous();
  if (t.dim() == 2) t = t.unsqueeze(2);
  NR_CHECK_MSG(t.dim() == 3 && t.size(2) >= 1 && t.size(2) <= 4,
               "tensor_to_image expects [H, W, C<=4], got {}", format("{}", t.sizes()));
  Image img(static_cast<int>(t.size(1)), static_cast<int>(t.size(0)), static_cast<int>(t.size(2)));
  std::memcpy(img.data(), t.data_ptr<float>(), img.values().size() * sizeof(float));
  return img;
}

std::pair<torch::Tensor, torch::Tensor> rays_to_tensors(const std::vector<Ray>& rays) {
  auto n = static_cast<int64_t>(rays.size());
  auto o = torch::empty({n, 3}, torch::kFloat32), d = torch::empty({n, 3}, torch::kFloat32);
  float* po = o.data_ptr<float>();
  float* pd = d.data_ptr<float>();
  for (int64_t i = 0; i < n; ++i) {
    const Ray& r = rays[static_cast<size_t>(i)];
    for (int k = 0; k < 3; ++k) {
      po[3 * i + k] = r.o[k];
      pd[3 * i + k] = r.d[k];
    }
  }
  return {o, d};
}

void check_shape(const torch::Tensor& t, const std::vector<int64_t>& expected, const char* what) {
  bool ok = t.dim() == static_cast<int64_t>(expected.size());
  for (size_t i = 0; ok && i < expected.size(); ++i)
    ok = expected[i] < 0 || t.size(static_cast<int64_t>(i)) == expected[i];
  if (!ok) {
    std::vector<std::string> e;
    for (int64_t v : expected) e.push_back(v < 0 ? "*" : std::to_string(v));
    throw InternalError(format("tensor {} has shape {}, expected [{}]", what,
                               format("{}", t.sizes()), join(e, ", ")));
  }
}

void init_runtime() {
  static std::once_flag once;
  std::call_once(once, [] {
    // LibTorch allocates and frees activation and gradient buffers of many MiB every training
    // step. glibc serves blocks above its mmap threshold with fresh mmap()s and returns them
    // on free, so every step pays first-touch page faults again (about 17 us per 4 KiB page on
    // the development VMs: 70 ms for one 16 MiB activation). Serving them from the heap and
    // keeping freed memory there lets the next step reuse pages that are already mapped.
    mallopt(M_MMAP_THRESHOLD, 1 << 30);
    mallopt(M_TRIM_THRESHOLD, 1 << 30);
    register_component_version("libtorch", TORCH_VERSION);
    add_thread_count_hook("openblas", [](int n) {
      // LibTorch's matrix products run in OpenBLAS, whose own pool would otherwise take every
      // core whatever the thread setting says. Looked up at run time: the BLAS LibTorch loads
      // may not be OpenBLAS.
      using SetThreads = void (*)(int);
      if (auto set = reinterpret_cast<SetThreads>(dlsym(RTLD_DEFAULT, "openblas_set_num_threads")))
        set(n);
    });
    add_thread_count_hook("libtorch", [](int n) {
      // LibTorch's own kernels get one thread, measured: its OpenMP workers spin after every
      // op and fight OpenBLAS's pool and nrlab's for the cores. On 2 cores, MLP training
      // (forward + backward + Adam, batch 65536) ran 0.67 M samples/s with LibTorch on 2
      // threads and 0.99 M/s on 1; image_fit 0.58 against 0.80 M samples/s. The hot loops are
      // nrlab's fused kernels (nrlab's pool, n threads) and matrix products (OpenBLAS, n).
      (void)n;
      at::set_num_threads(1);
      // The inter-op pool can only be sized before its first use; later calls throw.
      try {
        at::set_num_interop_threads(n);
      } catch (const std::exception&) {
      }
    });
  });
}

torch::Tensor empty_large(at::IntArrayRef sizes, const torch::Tensor& like) {
  int64_t numel = 1;
  for (int64_t s : sizes) numel *= s;
  const size_t bytes = size_t(numel) * like.element_size();
  if (bytes < kHugePageMinBytes) return torch::empty(sizes, like.options());
  void* p = huge_page_alloc(bytes);
  return torch::from_blob(
      p, sizes, [](void* q) { huge_page_free(q); }, like.options());
}

namespace {

/// Bytes per row (dimension 0) of a contiguous tensor with at least one dimension; also for a
/// tensor of no rows.
size_t row_bytes(const torch::Tensor& t) {
  int64_t elements = 1;
  for (int64_t d = 1; d < t.dim(); ++d) elements *= t.size(d);
  return static_cast<size_t>(elements) * t.element_size();
}

/// The row copies of gather_rows() (row i of `to` from row index[i] of `from`) and
/// scatter_rows() (the other way round), in parallel; each chunk checks its indices against
/// `rows` (the indexed tensor's) before it copies.
void copy_rows(const torch::Tensor& from_t, torch::Tensor& to_t, const torch::Tensor& index, bool gather,
               const char* what) {
  const torch::Tensor& indexed = gather ? from_t : to_t;
  NR_CHECK_MSG(from_t.device().is_cpu() && to_t.device().is_cpu() && from_t.is_contiguous() && to_t.is_contiguous() &&
                   from_t.dim() >= 1 && from_t.dim() == to_t.dim() && from_t.scalar_type() == to_t.scalar_type() &&
                   row_bytes(from_t) == row_bytes(to_t) && (gather ? to_t : from_t).size(0) == index.numel(),
               "{}: needs contiguous CPU tensors of one dtype and row shape, [index rows] on the unindexed side", what);
  NR_CHECK_MSG(index.scalar_type() == torch::kInt64 && index.dim() == 1 && index.is_contiguous(),
               "{}: the index must be a contiguous 1-D int64 tensor", what);
  const size_t bytes = row_bytes(from_t);
  const int64_t rows = indexed.size(0);
  const auto* from = static_cast<const char*>(from_t.data_ptr());
  auto* to = static_cast<char*>(to_t.data_ptr());
  const int64_t* ip = index.data_ptr<int64_t>();
  const int64_t grain = std::max<int64_t>(1, (64 << 10) / static_cast<int64_t>(std::max<size_t>(1, bytes)));
  parallel_for(index.numel(), grain, [&](int64_t b, int64_t e, int) {
    bool ok = true;
    for (int64_t i = b; i < e; ++i) ok &= ip[i] >= 0 && ip[i] < rows;
    NR_CHECK_MSG(ok, "{}: an index is outside [0, {})", what, rows);
    for (int64_t i = b; i < e; ++i) {
      const int64_t src = gather ? ip[i] : i, dst = gather ? i : ip[i];
      std::memcpy(to + dst * static_cast<int64_t>(bytes), from + src * static_cast<int64_t>(bytes), bytes);
    }
  });
}

}  // namespace

torch::Tensor gather_rows(const torch::Tensor& src, const torch::Tensor& index) {
  NR_CHECK_MSG(src.dim() >= 1, "gather_rows: src needs a dimension to index");
  std::vector<int64_t> sizes = src.sizes().vec();
  sizes[0] = index.numel();
  torch::Tensor out = empty_large(sizes, src);
  copy_rows(src, out, index, true, "gather_rows");
  return out;
}

void scatter_rows(torch::Tensor& dst, const torch::Tensor& index, const torch::Tensor& src) {
  copy_rows(src, dst, index, false, "scatter_rows");
}

}  // namespace nrlab::neural
