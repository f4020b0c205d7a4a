// Conversions between nrlab's core types and torch::Tensor. core/ never includes LibTorch;
// this is the one place where images and rays cross into tensors and back.
#pragma once

#include <vector>

#include <torch/torch.h>

#include "core/image/image.h"
#include "core/math/ray.h"
#include "neural/runtime.h"

namespace nrlab::neural {

/// An uninitialised tensor with like's dtype; one of at least 1 MiB lives in huge pages
/// (core/base/huge_pages.h: a fresh 54 MiB buffer costs 240 ms of page faults with 4 KiB pages
/// on the development VMs) from the reusable block cache, so a buffer allocated every step
/// (gradients, saved activations) costs its page faults once.
torch::Tensor empty_large(at::IntArrayRef sizes, const torch::Tensor& like);

/// src's rows (dimension 0) at `index` (contiguous 1-D int64, every entry in range: checked),
/// as a new contiguous tensor: the rows copied in parallel, without autograd. LibTorch's
/// index_select and index_copy_ ran these copies on one thread, at up to 2.5 ms of a NeRF step.
torch::Tensor gather_rows(const torch::Tensor& src, const torch::Tensor& index);
/// dst[index[i]] = src[i] for every i (dst and src contiguous, same dtype and row shape; the
/// indices distinct, else which row lands is unspecified), in parallel, without autograd.
void scatter_rows(torch::Tensor& dst, const torch::Tensor& index, const torch::Tensor& src);

/// [H, W, C] float32 tensor (a copy) of an image.
torch::Tensor image_to_tensor(const Image& image);
/// An image from a [H, W, C] (C in 1..4) or [H, W] float tensor of any device or dtype.
/// InternalError on other shapes.
Image tensor_to_image(const torch::Tensor& tensor);

/// Origins and directions of rays as two [N, 3] float32 tensors (world space).
std::pair<torch::Tensor, torch::Tensor> rays_to_tensors(const std::vector<Ray>& rays);

/// Checks a tensor's shape against `expected` (-1 matches any size), naming `what` in the
/// error; module boundaries use it (NR_CHECK_SHAPE).
void check_shape(const torch::Tensor& t, const std::vector<int64_t>& expected, const char* what);

}  // namespace nrlab::neural

#define NR_CHECK_SHAPE(tensor, ...) ::nrlab::neural::check_shape((tensor), {__VA_ARGS__}, #tensor)
