#include "neural/encoding/hashgrid_reference.h"

#include "core/base/check.h"
#include "neural/interop.h"

namespace nrlab::neural {

namespace {

constexpr int64_t kMask32 = 0xFFFFFFFFll;

/// p = x * scale + 0.5 rounded once, like the kernels' fma: in float64 the product of two
/// float32 values is exact, so only the final conversion rounds (for float32 inputs).
torch::Tensor positions(const torch::Tensor& x, float scale) {
  if (x.scalar_type() == torch::kFloat32)
    return (x.to(torch::kFloat64) * static_cast<double>(scale) + 0.5).to(torch::kFloat32);
  return x * static_cast<double>(scale) + 0.5;
}

/// Cell coordinates as uint32 values held in int64: floor(p) clamped to the int32 range (NaN to
/// its minimum), then taken modulo 2^32 (so -1 becomes 2^32 - 1).
torch::Tensor cells(const torch::Tensor& floor_p) {
  const double lo = -2147483648.0;
  const double hi = floor_p.scalar_type() == torch::kFloat32 ? 2147483520.0 : 2147483647.0;
  torch::Tensor c = torch::nan_to_num(floor_p, lo, hi, lo).clamp(lo, hi).to(torch::kInt64);
  return torch::bitwise_and(c, kMask32);
}

/// (c * prime) mod 2^32 for c in [0, 2^32), without int64 overflow: the prime's two 16-bit
/// halves are multiplied separately.
torch::Tensor mul_mod32(const torch::Tensor& c, uint32_t prime) {
  const int64_t lo = prime & 0xFFFFu, hi = prime >> 16;
  return torch::bitwise_and(c * lo + torch::bitwise_and(c * hi, 0xFFFF) * 65536, kMask32);
}

/// Level-local rows [N, 2^D] of the corners of cells `cell` ([N, D] int64).
torch::Tensor corner_rows(const HashGridLayout& layout, const HashGridLevel& lv,
                          const torch::Tensor& cell) {
  const int64_t n = cell.size(0);
  torch::Tensor rows;
  for (int d = 0; d < layout.n_dims; ++d) {
    torch::Tensor c0 = cell.select(1, d);
    torch::Tensor c1 = torch::bitwise_and(c0 + 1, kMask32);
    // [N, 2]: the term of dimension d for the lower and the upper vertex.
    torch::Tensor pair =
        lv.dense ? torch::stack({c0 * int64_t(lv.strides[d]), c1 * int64_t(lv.strides[d])}, 1)
                 : torch::stack(
                       {mul_mod32(c0, kHashGridPrimes[d]), mul_mod32(c1, kHashGridPrimes[d])}, 1);
    if (d == 0) {
      rows = pair;
    } else {
      // Corner k = bit_d * 2^d + (corner of the dimensions before d).
      torch::Tensor a = pair.unsqueeze(2), b = rows.unsqueeze(1);
      rows = (lv.dense ? torch::bitwise_and(a + b, kMask32) : torch::bitwise_xor(a, b))
                 .reshape({n, -1});
    }
  }
  if (lv.dense) return torch::remainder(torch::bitwise_and(rows, kMask32), int64_t(lv.size));
  return torch::bitwise_and(rows, int64_t(layout.hashmap_size) - 1);
}

/// Corner weights [N, 2^D] from the fractional positions s ([N, D]), in the kernels' order.
torch::Tensor corner_weights(const HashGridLayout& layout, const torch::Tensor& s) {
  const int64_t n = s.size(0);
  torch::Tensor w1 =
      layout.interpolation == HashGridInterpolation::Smoothstep ? s * s * (3 - 2 * s) : s;
  torch::Tensor w0 = 1 - w1;
  torch::Tensor w;
  for (int d = 0; d < layout.n_dims; ++d) {
    torch::Tensor pair = torch::stack({w0.select(1, d), w1.select(1, d)}, 1);
    w = d == 0 ? pair : (pair.unsqueeze(2) * w.unsqueeze(1)).reshape({n, -1});
  }
  return w;
}

void check_inputs(const HashGridLayout& layout, const torch::Tensor& x,
                  const torch::Tensor& table) {
  NR_CHECK_MSG(x.scalar_type() == table.scalar_type(), "hashgrid reference: dtypes differ");
  NR_CHECK_SHAPE(x, -1, layout.n_dims);
  NR_CHECK_SHAPE(table, static_cast<int64_t>(layout.n_entries), layout.n_features);
}

}  // namespace

torch::Tensor hashgrid_reference_corner_indices(const HashGridLayout& layout, int level,
                                                const torch::Tensor& x) {
  NR_CHECK_SHAPE(x, -1, layout.n_dims);
  const HashGridLevel& lv = layout.levels.at(static_cast<size_t>(level));
  torch::NoGradGuard no_grad;
  return corner_rows(layout, lv, cells(torch::floor(positions(x, lv.scale))));
}

torch::Tensor hashgrid_reference_forward(const HashGridLayout& layout, const torch::Tensor& x,
                                         const torch::Tensor& table) {
  check_inputs(layout, x, table);
  const int64_t n = x.size(0);
  const int64_t n_corners = int64_t(1) << layout.n_dims;
  // Per level: global table rows and corner weights of every point's cell.
  std::vector<torch::Tensor> rows, weights;
  for (const HashGridLevel& lv : layout.levels) {
    torch::Tensor p = positions(x, lv.scale);
    torch::Tensor floor_p = torch::floor(p).detach();
    torch::Tensor s = p - floor_p;  // d s / d x = scale
    {
      torch::NoGradGuard no_grad;
      rows.push_back(corner_rows(layout, lv, cells(floor_p)) + static_cast<int64_t>(lv.offset));
    }
    weights.push_back(corner_weights(layout, s));
  }
  // One gather for all levels and corners (one dense table gradient in backward, not one per
  // level), then the weighted sum over each level's corners.
  const int64_t n_levels = layout.n_levels(), n_features = layout.n_features;
  torch::Tensor all_rows = torch::stack(rows, 1).reshape({-1});
  torch::Tensor values = table.index_select(0, all_rows).view({n, n_levels, n_corners, n_features});
  torch::Tensor w = torch::stack(weights, 1).unsqueeze(3);  // [N, L, K, 1]
  return (values * w).sum(2).reshape({n, n_levels * n_features});
}

}  // namespace nrlab::neural
