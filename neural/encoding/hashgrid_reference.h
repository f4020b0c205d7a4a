// The hash encoding from plain LibTorch ops (gsplat's _torch_impl.py pattern): floor, integer
// index arithmetic, the hash, index_select and the interpolation weights, differentiated by
// autograd. It follows hashgrid_kernels.h's conventions to the bit where it can (positions,
// cells, indices, weights), so tests compare the fused loops against it; the benchmark uses it
// as the baseline. Slow and memory-hungry: every level's index_select has a dense backward the
// size of that level's table.
#pragma once

#include <torch/torch.h>

#include "neural/encoding/hashgrid_kernels.h"

namespace nrlab::neural {

/// x: [N, D] float32 or float64 (CPU); table: [layout.n_entries, F] of the same dtype.
/// Returns [N, L * F] (level-major), differentiable with respect to x and table (also twice,
/// except through the cell indices, which are piecewise constant).
torch::Tensor hashgrid_reference_forward(const HashGridLayout& layout, const torch::Tensor& x,
                                         const torch::Tensor& table);

/// Table rows [N, 2^D] int64 (level-local) of the corners of the cells holding `x` on `level`:
/// corner k takes the upper vertex along dimension d when bit d of k is set.
torch::Tensor hashgrid_reference_corner_indices(const HashGridLayout& layout, int level,
                                                const torch::Tensor& x);

}  // namespace nrlab::neural
