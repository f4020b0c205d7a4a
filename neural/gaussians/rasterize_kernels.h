// The fused splatting kernels behind rasterize() (rasterize.h has the model they compute):
// per-Gaussian projection, binning into tiles with a per-tile depth sort, front-to-back
// compositing per tile and the backward pass, all on raw arrays (no LibTorch), in float or
// double (the latter for gradient checks).
//
// Parallel and deterministic: projection and its backward run over Gaussians, compositing and
// its backward over tiles. The backward writes each (Gaussian, tile) pair's gradient into its
// own record, and each Gaussian then sums its records in a fixed (tile) order, so the gradients
// are the same bits for any thread count.
#pragma once

#include <cstdint>
#include <vector>

#include "neural/gaussians/splat_camera.h"

namespace nrlab::neural::splat {

/// The per-Gaussian inputs, N rows each (rasterize()'s tensors as raw arrays).
template <class T>
struct GaussianArrays {
  const T* means = nullptr;           ///< [N, 3] world space
  const T* log_scales = nullptr;      ///< [N, 3]
  const T* quats = nullptr;           ///< [N, 4] w, x, y, z
  const T* opacity_logits = nullptr;  ///< [N]
  const T* colors = nullptr;          ///< [N, 3]
  const T* mean2d_offset = nullptr;   ///< [N, 2] added to the 2D means, or null
  int64_t n = 0;
};

/// Projection results per Gaussian (what compositing reads), and the tile lists.
template <class T>
struct Projection {
  std::vector<T> mean2d;      ///< [N, 2] pixels
  std::vector<T> conic;       ///< [N, 3] A, B, C of the inverse 2D covariance
  std::vector<T> opacity;     ///< [N] sigmoid of the logit
  std::vector<T> depth;       ///< [N] camera-space z
  std::vector<int32_t> radius;  ///< [N] pixels, 0 = culled
  std::vector<int32_t> rect;    ///< [N, 4] tile range x0, y0, x1, y1 (x1, y1 exclusive)
  // Bins. Entries are the (Gaussian, tile) pairs, numbered Gaussian by Gaussian (Gaussian i's
  // are [gaussian_offset[i], gaussian_offset[i + 1]), its tiles in row order); each tile lists
  // its entries sorted front to back.
  std::vector<int64_t> gaussian_offset;  ///< [N + 1]
  std::vector<int32_t> entry_gaussian;   ///< [entries] the Gaussian of each entry
  std::vector<int64_t> tile_offset;      ///< [tiles + 1] tile t's list is [tile_offset[t], ...[t + 1])
  std::vector<int32_t> tile_entries;     ///< [entries] entry numbers, per tile, front to back
  int tiles_x = 0, tiles_y = 0;
};

/// Per-pixel state the backward pass needs.
template <class T>
struct PixelState {
  std::vector<T> final_transmittance;  ///< [H * W]
  std::vector<int32_t> n_contributors; ///< [H * W] list position + 1 of the last contributor
};

/// Projects every Gaussian and bins them: fills `out` (resized).
template <class T>
void project_and_bin(const GaussianArrays<T>& g, const SplatCamera& camera,
                     const RasterOptions& options, Projection<T>& out);

/// Composites every tile: image [H, W, 3] (colour + T background) and alpha [H, W] (1 - T).
template <class T>
void composite_tiles(const GaussianArrays<T>& g, const Projection<T>& p, const SplatCamera& camera,
                     const RasterOptions& options, const T background[3], T* image, T* alpha,
                     PixelState<T>& state);

/// Gradients of the Gaussians from dL/d(image) ([H, W, 3]): writes (overwrites) every output
/// array (same shapes as the inputs; mean2d_grad may be null).
template <class T>
struct GaussianGrads {
  T* means = nullptr;
  T* log_scales = nullptr;
  T* quats = nullptr;
  T* opacity_logits = nullptr;
  T* colors = nullptr;
  T* mean2d = nullptr;
};
template <class T>
void backward(const GaussianArrays<T>& g, const Projection<T>& p, const PixelState<T>& state,
              const SplatCamera& camera, const RasterOptions& options, const T background[3],
              const T* image_grad, const GaussianGrads<T>& grads);

}  // namespace nrlab::neural::splat
