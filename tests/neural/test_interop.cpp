#include <dlfcn.h>

#include "core/base/error.h"
#include "core/base/parallel.h"
#include "neural/interop.h"
#include "tests/testing/testing.h"

namespace nrlab {
namespace {

TEST(Interop, ImageTensorRoundTrip) {
  Image img(5, 3, 3);
  for (int y = 0; y < 3; ++y)
    for (int x = 0; x < 5; ++x)
      img.set_rgb(x, y, {static_cast<float>(x), static_cast<float>(y), 0.5f});
  torch::Tensor t = neural::image_to_tensor(img);
  EXPECT_EQ(t.sizes(), (std::vector<int64_t>{3, 5, 3}));
  EXPECT_FLOAT_EQ(t[2][4][0].item<float>(), 4.f);
  EXPECT_FLOAT_EQ(t[2][4][1].item<float>(), 2.f);
  Image back = neural::tensor_to_image(t.to(torch::kFloat64));
  EXPECT_EQ(back.values(), img.values());
  EXPECT_THROW(neural::tensor_to_image(torch::zeros({2, 2, 5})), InternalError);
  NR_EXPECT_THROW_MSG(NR_CHECK_SHAPE(t, -1, 4, 3), InternalError,
                      "tensor t has shape [3, 5, 3], expected [*, 4, 3]");
}

TEST(Interop, GatherAndScatterRowsAreIndexSelectAndIndexCopy) {
  // 1-D and 2-D, float32 and int64, rows large enough for the huge-page buffers; 1 and 2
  // threads; out-of-range indices are refused.
  for (int threads : {1, 2}) {
    set_num_threads(threads);
    for (auto sizes : {std::vector<int64_t>{50000}, std::vector<int64_t>{50000, 32}, std::vector<int64_t>{7, 3}}) {
      torch::Tensor src = torch::randn(sizes);
      torch::Tensor index = torch::randint(0, sizes[0], {sizes[0] * 2}, torch::kInt64);
      EXPECT_TRUE(torch::equal(neural::gather_rows(src, index), src.index_select(0, index)));
      torch::Tensor ints = torch::randint(-100, 100, sizes, torch::kInt64);
      EXPECT_TRUE(torch::equal(neural::gather_rows(ints, index), ints.index_select(0, index)));
      torch::Tensor perm = torch::randperm(sizes[0], torch::kInt64).narrow(0, 0, sizes[0] / 2 + 1).contiguous();
      torch::Tensor rows = src.index_select(0, perm).mul(2);
      torch::Tensor a = src.clone(), b = src.clone();
      neural::scatter_rows(a, perm, rows);
      b.index_copy_(0, perm, rows);
      EXPECT_TRUE(torch::equal(a, b));
    }
  }
  set_num_threads(0);
  torch::Tensor src = torch::zeros({4, 2});
  NR_EXPECT_THROW_MSG(neural::gather_rows(src, torch::tensor({0, 4}, torch::kInt64)), InternalError, "outside [0, 4)");
  NR_EXPECT_THROW_MSG(neural::gather_rows(src, torch::tensor({-1}, torch::kInt64)), InternalError, "outside");
  NR_EXPECT_THROW_MSG(neural::scatter_rows(src, torch::tensor({1}, torch::kInt64), torch::zeros({1, 3})), InternalError,
                      "row shape");
  EXPECT_EQ(neural::gather_rows(src, torch::zeros({0}, torch::kInt64)).sizes(), (std::vector<int64_t>{0, 2}));
}

TEST(Interop, OneThreadSettingSizesOpenBlasAndKeepsLibTorchIntraOpAtOne) {
  neural::init_runtime();
  using GetThreads = int (*)();
  auto openblas_threads =
      reinterpret_cast<GetThreads>(dlsym(RTLD_DEFAULT, "openblas_get_num_threads"));
  set_num_threads(2);
  EXPECT_EQ(num_threads(), 2);
  EXPECT_EQ(at::get_num_threads(), 1);  // by design: see init_runtime()
  if (openblas_threads) {
    EXPECT_EQ(openblas_threads(), 2);
  }
  set_num_threads(1);
  if (openblas_threads) {
    EXPECT_EQ(openblas_threads(), 1);
  }
  set_num_threads(0);
}

}  // namespace
}  // namespace nrlab
