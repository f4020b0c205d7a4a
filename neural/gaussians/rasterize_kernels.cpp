#include "neural/gaussians/rasterize_kernels.h"

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <limits>
#include <numeric>
#include <type_traits>

#include "core/base/check.h"
#include "core/base/parallel.h"

namespace nrlab::neural::splat {

namespace {

using Mat3 = std::array<std::array<double, 3>, 3>;
constexpr int kTile = kSplatTile;
constexpr int kTilePixels = kTile * kTile;

/// exp(x) for the compositing loops: for float a branch-free Cephes-style polynomial that GCC
/// vectorizes (about 2 ulp on [-87, 0]; inputs below -87 give exp(-87), far under any alpha
/// threshold; callers pass x <= 0), for double std::exp (the gradient-check path). Forward and
/// backward call the same function, so they make the same skip and stop decisions.
template <class T>
inline T splat_exp(T x) {
  if constexpr (std::is_same_v<T, double>) {
    return std::exp(x);
  } else {
    x = std::max(x, -87.f);
    // x = n ln2 + r, |r| <= ln2 / 2; n rounded to nearest by the 1.5 x 2^23 trick.
    const float n = (x * 1.44269504088896341f + 12582912.f) - 12582912.f;
    const float r = (x - n * 0.693359375f) - n * -2.12194440e-4f;
    float p = 1.9875691500e-4f;
    p = p * r + 1.3981999507e-3f;
    p = p * r + 8.3334519073e-3f;
    p = p * r + 4.1665795894e-2f;
    p = p * r + 1.6666665459e-1f;
    p = p * r + 5.0000001201e-1f;
    p = p * r * r + r + 1.f;
    return p * std::bit_cast<float>((static_cast<int32_t>(n) + 127) << 23);
  }
}

/// Everything the projection of one Gaussian computes, in double (a few hundred flops per
/// Gaussian: the precision costs nothing and keeps huge and tiny scales finite). The backward
/// pass recomputes it instead of storing it.
struct GaussianProjection {
  bool visible = false;
  std::array<double, 3> p{};       ///< camera space
  double u = 0, v = 0;             ///< x / z and y / z, clamped for the Jacobian
  bool u_clamped = false, v_clamped = false;
  std::array<double, 4> qhat{};    ///< unit quaternion
  double qnorm = 0;
  std::array<double, 3> scale{};   ///< exp(log_scale)
  Mat3 rot{};                      ///< rotation of the unit quaternion
  Mat3 sigma{};                    ///< 3D covariance
  std::array<std::array<double, 3>, 2> jw{};  ///< J R (2x3)
  double a = 0, b = 0, c = 0, det = 0;        ///< 2D covariance (low-pass included)
  double mx = 0, my = 0;                      ///< 2D mean, pixels
  double opacity = 0;
};

template <class T>
GaussianProjection project_one(const GaussianArrays<T>& g, int64_t i, const SplatCamera& cam,
                               const RasterOptions& o) {
  GaussianProjection r;
  const T* m = g.means + 3 * i;
  const auto& R = cam.rotation;
  for (int k = 0; k < 3; ++k)
    r.p[k] = R[3 * k] * m[0] + R[3 * k + 1] * m[1] + R[3 * k + 2] * m[2] + cam.translation[k];
  const double z = r.p[2];
  // The centre decides: behind the near plane (or NaN), the Gaussian is culled.
  if (!(z >= o.near)) return r;
  const T* q = g.quats + 4 * i;
  r.qnorm = std::sqrt(double(q[0]) * q[0] + double(q[1]) * q[1] + double(q[2]) * q[2] + double(q[3]) * q[3]);
  if (!(r.qnorm > 0) || !std::isfinite(r.qnorm)) return r;  // no rotation: nothing to draw
  for (int k = 0; k < 4; ++k) r.qhat[k] = q[k] / r.qnorm;
  const double w = r.qhat[0], x = r.qhat[1], y = r.qhat[2], zq = r.qhat[3];
  r.rot = {{{1 - 2 * (y * y + zq * zq), 2 * (x * y - w * zq), 2 * (x * zq + w * y)},
            {2 * (x * y + w * zq), 1 - 2 * (x * x + zq * zq), 2 * (y * zq - w * x)},
            {2 * (x * zq - w * y), 2 * (y * zq + w * x), 1 - 2 * (x * x + y * y)}}};
  for (int k = 0; k < 3; ++k) r.scale[k] = std::exp(double(g.log_scales[3 * i + k]));
  // Sigma = M M^T with M = rot diag(scale).
  for (int a = 0; a < 3; ++a)
    for (int b = 0; b < 3; ++b) {
      double s = 0;
      for (int k = 0; k < 3; ++k) s += r.rot[a][k] * r.rot[b][k] * r.scale[k] * r.scale[k];
      r.sigma[a][b] = s;
    }
  // The EWA Jacobian at the clamped direction (the original's 1.3 x field-of-view guard).
  const double u = r.p[0] / z, v = r.p[1] / z;
  const double ulo = -1.3 * cam.cx / cam.fx, uhi = 1.3 * (cam.width - cam.cx) / cam.fx;
  const double vlo = -1.3 * cam.cy / cam.fy, vhi = 1.3 * (cam.height - cam.cy) / cam.fy;
  r.u = std::clamp(u, ulo, uhi);
  r.v = std::clamp(v, vlo, vhi);
  r.u_clamped = u < ulo || u > uhi;
  r.v_clamped = v < vlo || v > vhi;
  const double j00 = cam.fx / z, j02 = -cam.fx * r.u / z, j11 = cam.fy / z, j12 = -cam.fy * r.v / z;
  for (int k = 0; k < 3; ++k) {
    r.jw[0][k] = j00 * R[k] + j02 * R[6 + k];
    r.jw[1][k] = j11 * R[3 + k] + j12 * R[6 + k];
  }
  // V = (J R) Sigma (J R)^T + low_pass I.
  double vv[2][2];
  for (int a = 0; a < 2; ++a)
    for (int b = 0; b < 2; ++b) {
      double s = 0;
      for (int k = 0; k < 3; ++k)
        for (int l = 0; l < 3; ++l) s += r.jw[a][k] * r.sigma[k][l] * r.jw[b][l];
      vv[a][b] = s;
    }
  r.a = vv[0][0] + o.low_pass;
  r.b = 0.5 * (vv[0][1] + vv[1][0]);
  r.c = vv[1][1] + o.low_pass;
  r.det = r.a * r.c - r.b * r.b;
  if (!(r.det > 0) || !std::isfinite(r.det)) return r;
  r.mx = cam.fx * u + cam.cx;
  r.my = cam.fy * v + cam.cy;
  if (g.mean2d_offset) {
    r.mx += g.mean2d_offset[2 * i];
    r.my += g.mean2d_offset[2 * i + 1];
  }
  const double logit = g.opacity_logits[i];
  r.opacity = logit >= 0 ? 1 / (1 + std::exp(-logit)) : std::exp(logit) / (1 + std::exp(logit));
  r.visible = std::isfinite(r.mx) && std::isfinite(r.my);
  return r;
}

/// The tile range of a projected Gaussian, from its 3-sigma radius; false when it is empty.
bool tile_range(const GaussianProjection& r, int tiles_x, int tiles_y, int32_t& radius, int32_t rect[4]) {
  const double mid = 0.5 * (r.a + r.c);
  const double lambda = mid + std::sqrt(std::max(0.1, mid * mid - r.det));
  const double rad = std::ceil(3 * std::sqrt(lambda));
  // Clamped only to keep the integers in range: the tile range clamps anyway.
  const double big = 1 << 28;
  const double rr = std::min(rad, big);
  auto range = [&](double centre, int tiles, int32_t& lo, int32_t& hi) {
    lo = static_cast<int32_t>(std::clamp(std::floor((centre - rr) / kTile), 0.0, double(tiles)));
    hi = static_cast<int32_t>(std::clamp(std::floor((centre + rr) / kTile) + 1, 0.0, double(tiles)));
  };
  range(std::clamp(r.mx, -big, big), tiles_x, rect[0], rect[2]);
  range(std::clamp(r.my, -big, big), tiles_y, rect[1], rect[3]);
  radius = static_cast<int32_t>(rr);
  return rect[0] < rect[2] && rect[1] < rect[3];
}

/// The pixels of tile (tx, ty): local index l = ly * 16 + lx, those outside the image flagged.
struct TilePixels {
  int x0, y0;
  bool inside[kTilePixels];
  TilePixels(int tx, int ty, int width, int height) : x0(tx * kTile), y0(ty * kTile) {
    for (int l = 0; l < kTilePixels; ++l)
      inside[l] = x0 + l % kTile < width && y0 + l / kTile < height;
  }
};

}  // namespace

template <class T>
void project_and_bin(const GaussianArrays<T>& g, const SplatCamera& cam, const RasterOptions& o,
                     Projection<T>& out) {
  const int64_t n = g.n;
  out.tiles_x = (cam.width + kTile - 1) / kTile;
  out.tiles_y = (cam.height + kTile - 1) / kTile;
  out.mean2d.assign(2 * n, T(0));
  out.conic.assign(3 * n, T(0));
  out.opacity.assign(n, T(0));
  out.depth.assign(n, T(0));
  out.radius.assign(n, 0);
  out.rect.assign(4 * n, 0);
  // 1. Projection, in parallel over Gaussians.
  parallel_for(n, 1024, [&](int64_t begin, int64_t end, int) {
    for (int64_t i = begin; i < end; ++i) {
      const GaussianProjection r = project_one(g, i, cam, o);
      if (!r.visible) continue;
      int32_t radius = 0, rect[4];
      if (!tile_range(r, out.tiles_x, out.tiles_y, radius, rect)) continue;
      out.mean2d[2 * i] = static_cast<T>(r.mx);
      out.mean2d[2 * i + 1] = static_cast<T>(r.my);
      out.conic[3 * i] = static_cast<T>(r.c / r.det);
      out.conic[3 * i + 1] = static_cast<T>(-r.b / r.det);
      out.conic[3 * i + 2] = static_cast<T>(r.a / r.det);
      out.opacity[i] = static_cast<T>(r.opacity);
      out.depth[i] = static_cast<T>(r.p[2]);
      out.radius[i] = std::max<int32_t>(radius, 1);
      std::copy(rect, rect + 4, &out.rect[4 * i]);
    }
  });
  // 2. Entries, numbered Gaussian by Gaussian, and per-tile counts.
  const int64_t n_tiles = int64_t(out.tiles_x) * out.tiles_y;
  out.gaussian_offset.assign(n + 1, 0);
  for (int64_t i = 0; i < n; ++i) {
    const int32_t* rc = &out.rect[4 * i];
    const int64_t count = out.radius[i] > 0 ? int64_t(rc[2] - rc[0]) * (rc[3] - rc[1]) : 0;
    out.gaussian_offset[i + 1] = out.gaussian_offset[i] + count;
  }
  const int64_t entries = out.gaussian_offset[n];
  NR_CHECK_MSG(entries < std::numeric_limits<int32_t>::max(),
               "{} (Gaussian, tile) pairs: more than the rasterizer's 32-bit entry numbers", entries);
  out.entry_gaussian.resize(entries);
  out.tile_offset.assign(n_tiles + 1, 0);
  for (int64_t i = 0; i < n; ++i) {
    if (out.radius[i] == 0) continue;
    const int32_t* rc = &out.rect[4 * i];
    for (int ty = rc[1]; ty < rc[3]; ++ty)
      for (int tx = rc[0]; tx < rc[2]; ++tx) ++out.tile_offset[int64_t(ty) * out.tiles_x + tx + 1];
    std::fill(out.entry_gaussian.begin() + out.gaussian_offset[i],
              out.entry_gaussian.begin() + out.gaussian_offset[i + 1], static_cast<int32_t>(i));
  }
  std::partial_sum(out.tile_offset.begin(), out.tile_offset.end(), out.tile_offset.begin());
  // 3. Fill the tile lists in Gaussian order, then sort each by depth (stable: ties keep the
  // index order).
  out.tile_entries.resize(entries);
  {
    std::vector<int64_t> cursor(out.tile_offset.begin(), out.tile_offset.end() - 1);
    for (int64_t i = 0; i < n; ++i) {
      if (out.radius[i] == 0) continue;
      const int32_t* rc = &out.rect[4 * i];
      int64_t e = out.gaussian_offset[i];
      for (int ty = rc[1]; ty < rc[3]; ++ty)
        for (int tx = rc[0]; tx < rc[2]; ++tx)
          out.tile_entries[cursor[int64_t(ty) * out.tiles_x + tx]++] = static_cast<int32_t>(e++);
    }
  }
  // Keys (depth bits, entry): depths are >= near > 0, so their float bits order as integers;
  // entries of a tile were numbered in Gaussian order, so equal depths keep the index order.
  parallel_for(n_tiles, 4, [&](int64_t begin, int64_t end, int) {
    std::vector<uint64_t> keys;
    for (int64_t t = begin; t < end; ++t) {
      const int64_t lo = out.tile_offset[t], hi = out.tile_offset[t + 1];
      if constexpr (std::is_same_v<T, double>) {
        // The gradient-check path sorts by the full double depth.
        std::sort(out.tile_entries.begin() + lo, out.tile_entries.begin() + hi, [&](int32_t x, int32_t y) {
          const T dx = out.depth[out.entry_gaussian[x]], dy = out.depth[out.entry_gaussian[y]];
          return dx < dy || (dx == dy && x < y);
        });
        continue;
      }
      keys.resize(static_cast<size_t>(hi - lo));
      for (int64_t k = lo; k < hi; ++k) {
        const int32_t e = out.tile_entries[k];
        const auto depth = std::bit_cast<uint32_t>(static_cast<float>(out.depth[out.entry_gaussian[e]]));
        keys[static_cast<size_t>(k - lo)] = (uint64_t(depth) << 32) | static_cast<uint32_t>(e);
      }
      std::sort(keys.begin(), keys.end());
      for (int64_t k = lo; k < hi; ++k)
        out.tile_entries[k] = static_cast<int32_t>(keys[static_cast<size_t>(k - lo)] & 0xffffffffu);
    }
  });
}

template <class T>
void composite_tiles(const GaussianArrays<T>& g, const Projection<T>& p, const SplatCamera& cam,
                     const RasterOptions& o, const T background[3], T* image, T* alpha_out,
                     PixelState<T>& state) {
  const int64_t n_pixels = int64_t(cam.width) * cam.height;
  state.final_transmittance.assign(n_pixels, T(1));
  state.n_contributors.assign(n_pixels, 0);
  const T alpha_max = static_cast<T>(o.alpha_max), alpha_min = static_cast<T>(o.alpha_min);
  const T min_t = static_cast<T>(o.min_transmittance);
  const int64_t n_tiles = int64_t(p.tiles_x) * p.tiles_y;
  parallel_for(n_tiles, 1, [&](int64_t begin, int64_t end, int) {
    // Locals, not captures: GCC reloads captured values inside the pixel loop and then does
    // not vectorize it.
    const T amax = alpha_max, amin = alpha_min, mint = min_t;
    for (int64_t t = begin; t < end; ++t) {
      const TilePixels tile(static_cast<int>(t % p.tiles_x), static_cast<int>(t / p.tiles_x),
                            cam.width, cam.height);
      alignas(64) T trans[kTilePixels], rgb[3][kTilePixels], px[kTilePixels], py[kTilePixels];
      alignas(64) int32_t live[kTilePixels];  // 1 while the pixel composites, 0 once it stopped
      alignas(64) int32_t last[kTilePixels];
      bool any_live = false;
      for (int l = 0; l < kTilePixels; ++l) {
        trans[l] = 1;
        rgb[0][l] = rgb[1][l] = rgb[2][l] = 0;
        last[l] = 0;
        live[l] = tile.inside[l] ? 1 : 0;
        any_live |= tile.inside[l];
        px[l] = static_cast<T>(tile.x0 + l % kTile) + T(0.5);
        py[l] = static_cast<T>(tile.y0 + l / kTile) + T(0.5);
      }
      // Front to back over the tile's list; a pixel stops before its transmittance would
      // fall below min_t, the tile once every pixel has. The pixel loop has no branches (each
      // decision is a select), so it runs in vector lanes.
      const int64_t first = p.tile_offset[t], count = p.tile_offset[t + 1] - first;
      for (int64_t k = 0; k < count && any_live; ++k) {
        const int32_t gi = p.entry_gaussian[p.tile_entries[first + k]];
        const T mx = p.mean2d[2 * gi], my = p.mean2d[2 * gi + 1];
        const T ca = p.conic[3 * gi], cb = p.conic[3 * gi + 1], cc = p.conic[3 * gi + 2];
        const T op = p.opacity[gi];
        const T c0 = g.colors[3 * gi], c1 = g.colors[3 * gi + 1], c2 = g.colors[3 * gi + 2];
        const auto position = static_cast<int32_t>(k + 1);
        for (int l = 0; l < kTilePixels; ++l) {
          const T dx = px[l] - mx, dy = py[l] - my;
          const T power = T(-0.5) * (ca * dx * dx + cc * dy * dy) - cb * dx * dy;
          const T alpha = std::min(amax, op * splat_exp(std::min(power, T(0))));
          // & rather than &&: every operand is computed anyway, and no branch is implied.
          const bool ok = (live[l] != 0) & (power <= 0) & (alpha >= amin);
          const T next = trans[l] * (1 - alpha);
          const bool stop = ok & (next < mint);
          const bool add = ok & !stop;
          const T w = add ? alpha * trans[l] : T(0);
          rgb[0][l] += w * c0;
          rgb[1][l] += w * c1;
          rgb[2][l] += w * c2;
          trans[l] = add ? next : trans[l];
          live[l] = stop ? 0 : live[l];
          last[l] = add ? position : last[l];
        }
        int32_t still = 0;
        for (int l = 0; l < kTilePixels; ++l) still |= live[l];
        any_live = still != 0;
      }
      for (int l = 0; l < kTilePixels; ++l) {
        if (!tile.inside[l]) continue;
        const int64_t pix = int64_t(tile.y0 + l / kTile) * cam.width + tile.x0 + l % kTile;
        for (int ch = 0; ch < 3; ++ch) image[3 * pix + ch] = rgb[ch][l] + trans[l] * background[ch];
        alpha_out[pix] = 1 - trans[l];
        state.final_transmittance[pix] = trans[l];
        state.n_contributors[pix] = last[l];
      }
    }
  });
}

template <class T>
void backward(const GaussianArrays<T>& g, const Projection<T>& p, const PixelState<T>& state,
              const SplatCamera& cam, const RasterOptions& o, const T background[3],
              const T* image_grad, const GaussianGrads<T>& grads) {
  constexpr int kRecord = 9;  // d mean2d (2), d conic (3), d opacity, d colour (3)
  const int64_t n = g.n, entries = static_cast<int64_t>(p.entry_gaussian.size());
  std::vector<T> records(static_cast<size_t>(kRecord * entries), T(0));
  const T alpha_max = static_cast<T>(o.alpha_max), alpha_min = static_cast<T>(o.alpha_min);
  const int64_t n_tiles = int64_t(p.tiles_x) * p.tiles_y;

  // 1. Per tile, back to front: each entry's gradient summed over the tile's pixels in order.
  parallel_for(n_tiles, 1, [&](int64_t begin, int64_t end, int) {
    const T amax = alpha_max, amin = alpha_min;  // locals: see composite_tiles()
    for (int64_t t = begin; t < end; ++t) {
      const TilePixels tile(static_cast<int>(t % p.tiles_x), static_cast<int>(t / p.tiles_x),
                            cam.width, cam.height);
      alignas(64) T trans[kTilePixels], t_final[kTilePixels], px[kTilePixels], py[kTilePixels];
      alignas(64) T dpix[3][kTilePixels], accum[3][kTilePixels], last_color[3][kTilePixels];
      alignas(64) T last_alpha[kTilePixels], bg_dot[kTilePixels];
      alignas(64) int32_t last[kTilePixels];
      int32_t k_max = 0;
      for (int l = 0; l < kTilePixels; ++l) {
        px[l] = static_cast<T>(tile.x0 + l % kTile) + T(0.5);
        py[l] = static_cast<T>(tile.y0 + l / kTile) + T(0.5);
        last[l] = 0;
        trans[l] = t_final[l] = 1;
        last_alpha[l] = bg_dot[l] = 0;
        for (int ch = 0; ch < 3; ++ch) dpix[ch][l] = accum[ch][l] = last_color[ch][l] = 0;
        if (!tile.inside[l]) continue;
        const int64_t pix = int64_t(tile.y0 + l / kTile) * cam.width + tile.x0 + l % kTile;
        last[l] = state.n_contributors[pix];
        trans[l] = t_final[l] = state.final_transmittance[pix];
        for (int ch = 0; ch < 3; ++ch) {
          dpix[ch][l] = image_grad[3 * pix + ch];
          bg_dot[l] += background[ch] * dpix[ch][l];
        }
        k_max = std::max(k_max, last[l]);
      }
      const int64_t first = p.tile_offset[t];
      for (int64_t k = k_max - 1; k >= 0; --k) {
        const int32_t e = p.tile_entries[first + k];
        const int32_t gi = p.entry_gaussian[e];
        const T mx = p.mean2d[2 * gi], my = p.mean2d[2 * gi + 1];
        const T ca = p.conic[3 * gi], cb = p.conic[3 * gi + 1], cc = p.conic[3 * gi + 2];
        const T op = p.opacity[gi];
        const T* col = g.colors + 3 * gi;
        // Per-lane partial sums (lane j sums pixels j, j + 16, ...), added in lane order at
        // the end: the loop vectorizes without reordering any sum.
        constexpr int kLanes = 16;
        alignas(64) T lane[kRecord][kLanes] = {};
        const T c0 = col[0], c1 = col[1], c2 = col[2];
        for (int base = 0; base < kTilePixels; base += kLanes)
          for (int j = 0; j < kLanes; ++j) {
            const int l = base + j;
            const T dx = px[l] - mx, dy = py[l] - my;
            const T power = T(-0.5) * (ca * dx * dx + cc * dy * dy) - cb * dx * dy;
            const T gauss = splat_exp(std::min(power, T(0)));
            const T o_g = op * gauss;
            const T alpha = std::min(amax, o_g);
            const bool m = (k < last[l]) & (power <= 0) & (alpha >= amin);
            const T one_minus = 1 - alpha;
            // The transmittance in front of this Gaussian, recovered from the one behind it.
            const T tr = m ? trans[l] / one_minus : trans[l];
            trans[l] = tr;
            const T w = m ? alpha * tr : T(0);
            lane[6][j] += w * dpix[0][l];
            lane[7][j] += w * dpix[1][l];
            lane[8][j] += w * dpix[2][l];
            // The colour composited behind this Gaussian (normalized by its transmittance).
            const T la = last_alpha[l];
            const T a0 = m ? la * last_color[0][l] + (1 - la) * accum[0][l] : accum[0][l];
            const T a1 = m ? la * last_color[1][l] + (1 - la) * accum[1][l] : accum[1][l];
            const T a2 = m ? la * last_color[2][l] + (1 - la) * accum[2][l] : accum[2][l];
            accum[0][l] = a0;
            accum[1][l] = a1;
            accum[2][l] = a2;
            last_color[0][l] = m ? c0 : last_color[0][l];
            last_color[1][l] = m ? c1 : last_color[1][l];
            last_color[2][l] = m ? c2 : last_color[2][l];
            last_alpha[l] = m ? alpha : la;
            const T d_alpha = ((c0 - a0) * dpix[0][l] + (c1 - a1) * dpix[1][l] + (c2 - a2) * dpix[2][l]) * tr -
                              t_final[l] / one_minus * bg_dot[l];
            // Clamped at alpha_max, alpha depends on neither the opacity nor the shape.
            const T dg = m & (o_g < amax) ? d_alpha : T(0);
            lane[5][j] += gauss * dg;
            const T d_power = o_g * dg;
            lane[0][j] += d_power * (ca * dx + cb * dy);
            lane[1][j] += d_power * (cc * dy + cb * dx);
            lane[2][j] += d_power * T(-0.5) * dx * dx;
            lane[3][j] += d_power * -dx * dy;
            lane[4][j] += d_power * T(-0.5) * dy * dy;
          }
        T rec[kRecord] = {};
        for (int r = 0; r < kRecord; ++r)
          for (int j = 0; j < kLanes; ++j) rec[r] += lane[r][j];
        std::copy(rec, rec + kRecord, &records[static_cast<size_t>(kRecord) * e]);
      }
    }
  });

  // 2. Per Gaussian: its records summed in tile order, then back through the projection.
  parallel_for(n, 512, [&](int64_t begin, int64_t end, int) {
    for (int64_t i = begin; i < end; ++i) {
      double sum[kRecord] = {};
      for (int64_t e = p.gaussian_offset[i]; e < p.gaussian_offset[i + 1]; ++e)
        for (int k = 0; k < kRecord; ++k) sum[k] += records[static_cast<size_t>(kRecord * e + k)];
      for (int k = 0; k < 3; ++k) {
        grads.colors[3 * i + k] = static_cast<T>(sum[6 + k]);
        grads.means[3 * i + k] = grads.log_scales[3 * i + k] = 0;
        grads.quats[4 * i + k] = 0;
      }
      grads.quats[4 * i + 3] = 0;
      grads.opacity_logits[i] = 0;
      if (grads.mean2d) {
        grads.mean2d[2 * i] = static_cast<T>(sum[0]);
        grads.mean2d[2 * i + 1] = static_cast<T>(sum[1]);
      }
      if (p.radius[i] == 0) continue;
      const GaussianProjection r = project_one(g, i, cam, o);
      grads.opacity_logits[i] = static_cast<T>(sum[5] * r.opacity * (1 - r.opacity));
      // Conic -> 2D covariance: dL/dV = -Q G Q with Q the conic matrix and G = dL/dQ
      // (the off-diagonal B appears twice in the quadratic form, so G01 = dL/dB / 2).
      const double qa = r.c / r.det, qb = -r.b / r.det, qc = r.a / r.det;
      const double ga = sum[2], gb = 0.5 * sum[3], gc = sum[4];
      // Q G = [[qa ga + qb gb, qa gb + qb gc], [qb ga + qc gb, qb gb + qc gc]]
      const double m00 = qa * ga + qb * gb, m01 = qa * gb + qb * gc;
      const double m10 = qb * ga + qc * gb, m11 = qb * gb + qc * gc;
      const double dv[2][2] = {{-(m00 * qa + m01 * qb), -(m00 * qb + m01 * qc)},
                               {-(m10 * qa + m11 * qb), -(m10 * qb + m11 * qc)}};
      // V = JW Sigma JW^T: dSigma = JW^T dV JW, d(JW) = 2 dV JW Sigma.
      Mat3 dsigma{};
      for (int a = 0; a < 3; ++a)
        for (int b = 0; b < 3; ++b) {
          double s = 0;
          for (int k = 0; k < 2; ++k)
            for (int l = 0; l < 2; ++l) s += r.jw[k][a] * dv[k][l] * r.jw[l][b];
          dsigma[a][b] = s;
        }
      double djw[2][3];
      for (int a = 0; a < 2; ++a)
        for (int b = 0; b < 3; ++b) {
          double s = 0;
          for (int k = 0; k < 2; ++k)
            for (int l = 0; l < 3; ++l) s += dv[a][k] * r.jw[k][l] * r.sigma[l][b];
          djw[a][b] = 2 * s;
        }
      // JW = J R: dJ = dJW R^T (J's non-zero entries only).
      const auto& R = cam.rotation;
      auto dj = [&](int row, int col) {
        return djw[row][0] * R[3 * col] + djw[row][1] * R[3 * col + 1] + djw[row][2] * R[3 * col + 2];
      };
      const double dj00 = dj(0, 0), dj02 = dj(0, 2), dj11 = dj(1, 1), dj12 = dj(1, 2);
      // Camera-space position: through the 2D mean and the Jacobian (J02 = -fx u / z with
      // u = x / z unless clamped).
      const double x = r.p[0], y = r.p[1], z = r.p[2], z2 = z * z;
      const double fx = cam.fx, fy = cam.fy;
      std::array<double, 3> dp{fx / z * sum[0], fy / z * sum[1],
                               -(fx * x * sum[0] + fy * y * sum[1]) / z2};
      dp[2] += -fx / z2 * dj00 - fy / z2 * dj11;
      dp[2] += dj02 * (fx * r.u / z2 + (r.u_clamped ? 0 : fx * x / (z2 * z)));
      dp[2] += dj12 * (fy * r.v / z2 + (r.v_clamped ? 0 : fy * y / (z2 * z)));
      if (!r.u_clamped) dp[0] += dj02 * -fx / z2;
      if (!r.v_clamped) dp[1] += dj12 * -fy / z2;
      for (int k = 0; k < 3; ++k)
        grads.means[3 * i + k] = static_cast<T>(R[k] * dp[0] + R[3 + k] * dp[1] + R[6 + k] * dp[2]);
      // Sigma = M M^T, M = rot diag(scale): dM = 2 dSigma M.
      Mat3 drot{};
      for (int col = 0; col < 3; ++col) {
        double ds = 0;
        for (int row = 0; row < 3; ++row) {
          double dm = 0;
          for (int k = 0; k < 3; ++k) dm += dsigma[row][k] * r.rot[k][col];
          dm *= 2 * r.scale[col];  // (2 dSigma M)[row][col], M[k][col] = rot[k][col] scale[col]
          ds += dm * r.rot[row][col];
          drot[row][col] = dm * r.scale[col];
        }
        grads.log_scales[3 * i + col] = static_cast<T>(ds * r.scale[col]);
      }
      // Rotation -> unit quaternion -> the unnormalized one.
      const double w = r.qhat[0], qx = r.qhat[1], qy = r.qhat[2], qz = r.qhat[3];
      const auto& d = drot;
      const double dw = 2 * (-qz * d[0][1] + qy * d[0][2] + qz * d[1][0] - qx * d[1][2] - qy * d[2][0] + qx * d[2][1]);
      const double dx = 2 * (qy * d[0][1] + qz * d[0][2] + qy * d[1][0] - 2 * qx * d[1][1] - w * d[1][2] +
                             qz * d[2][0] + w * d[2][1] - 2 * qx * d[2][2]);
      const double dy = 2 * (-2 * qy * d[0][0] + qx * d[0][1] + w * d[0][2] + qx * d[1][0] + qz * d[1][2] -
                             w * d[2][0] + qz * d[2][1] - 2 * qy * d[2][2]);
      const double dz = 2 * (-2 * qz * d[0][0] - w * d[0][1] + qx * d[0][2] + w * d[1][0] - 2 * qz * d[1][1] +
                             qy * d[1][2] + qx * d[2][0] + qy * d[2][1]);
      const double dq[4] = {dw, dx, dy, dz};
      const double along = w * dw + qx * dx + qy * dy + qz * dz;
      for (int k = 0; k < 4; ++k)
        grads.quats[4 * i + k] = static_cast<T>((dq[k] - r.qhat[k] * along) / r.qnorm);
    }
  });
}

#define NRLAB_SPLAT_INSTANTIATE(T)                                                              \
  template void project_and_bin<T>(const GaussianArrays<T>&, const SplatCamera&,                \
                                   const RasterOptions&, Projection<T>&);                       \
  template void composite_tiles<T>(const GaussianArrays<T>&, const Projection<T>&,              \
                                   const SplatCamera&, const RasterOptions&, const T[3], T*, T*, \
                                   PixelState<T>&);                                             \
  template void backward<T>(const GaussianArrays<T>&, const Projection<T>&, const PixelState<T>&, \
                            const SplatCamera&, const RasterOptions&, const T[3], const T*,     \
                            const GaussianGrads<T>&);
NRLAB_SPLAT_INSTANTIATE(float)
NRLAB_SPLAT_INSTANTIATE(double)
#undef NRLAB_SPLAT_INSTANTIATE

}  // namespace nrlab::neural::splat
