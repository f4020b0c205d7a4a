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
