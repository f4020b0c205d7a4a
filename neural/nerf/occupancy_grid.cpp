#include "neural/nerf/occupancy_grid.h"

#include <algorithm>
#include <bit>
#include <cmath>

#include "core/base/check.h"
#include "core/base/error.h"
#include "core/base/format.h"
#include "core/base/parallel.h"

namespace nrlab::neural {

void OccupancyGridOptions::validate() const {
  if (resolution < 1 || resolution > 1024)
    throw Error(format("occupancy grid: resolution {} must be in [1, 1024]", resolution));
  if (box.empty() || !(min_component(box.diagonal()) > 0))
    throw Error("occupancy grid: the box must have a positive size on every axis");
  if (!(decay >= 0 && decay <= 1)) throw Error("occupancy grid: decay must be in [0, 1]");
}

OccupancyGrid::OccupancyGrid(const OccupancyGridOptions& o) : m_options(o) {
  o.validate();
  m_res = static_cast<size_t>(o.resolution);
  m_cell = o.box.diagonal() / static_cast<float>(o.resolution);
  m_density.assign(m_res * m_res * m_res, 0.f);
  m_bits.assign((m_density.size() + 63) / 64, 0);
  // Until the first update every cell counts as occupied: nothing is skipped before the
  // density field has been looked at.
  std::fill(m_bits.begin(), m_bits.end(), ~uint64_t{0});
  m_block_res = (m_res + kBlockCells - 1) / kBlockCells;
  m_blocks.assign(m_block_res * m_block_res * m_block_res, 1);
}

bool OccupancyGrid::occupied(int x, int y, int z) const {
  const size_t i = index(x, y, z);
  return (m_bits[i >> 6] >> (i & 63)) & 1;
}

bool OccupancyGrid::occupied_at(const Vec3f& p) const {
  if (!m_options.box.contains(p)) return false;
  const Vec3f u = (p - m_options.box.min) / m_cell;
  const int r = static_cast<int>(m_res) - 1;
  return occupied(std::clamp(static_cast<int>(u.x), 0, r), std::clamp(static_cast<int>(u.y), 0, r),
                  std::clamp(static_cast<int>(u.z), 0, r));
}

int64_t OccupancyGrid::occupied_count() const {
  // Bits past the last cell are never set: count whole words (NeRF logs this every step).
  int64_t n = 0;
  for (uint64_t word : m_bits) n += std::popcount(word);
  return n;
}

void OccupancyGrid::update(const DensityFn& density, Pcg32& rng) {
  // The cells to look at: all during warm-up, later a quarter drawn at random (with repeats)
  // plus every occupied one. They are listed in cell order (a cell drawn k times k times), so
  // consecutive points share the coarse levels' hash-grid entries instead of jumping across
  // the table at every point. The density field's evaluation is most of an update's time
  // (docs/measurements.md).
  const size_t n_cells = m_density.size();
  const bool warmup = m_updates < m_options.warmup_updates;
  std::vector<uint8_t> looks(n_cells, warmup ? 1 : 0);
  if (!warmup) {
    for (size_t k = 0; k < n_cells / 4; ++k) {
      uint8_t& c = looks[rng.uniform_u32(static_cast<uint32_t>(n_cells))];
      c = static_cast<uint8_t>(std::min(c + 1, 254));  // a cell drawn 255 times is drawn 254
    }
    for (size_t i = 0; i < n_cells; ++i) looks[i] += static_cast<uint8_t>((m_bits[i >> 6] >> (i & 63)) & 1);
  }
  // Blocks of cells, each with its own stream for the points: the same points for any thread
  // count. offsets[b] is the first list entry of block b.
  constexpr int64_t kBlock = 1 << 14;
  const int64_t n_blocks = (static_cast<int64_t>(n_cells) + kBlock - 1) / kBlock;
  std::vector<int64_t> offsets(static_cast<size_t>(n_blocks) + 1, 0);
  parallel_for(n_blocks, 1, [&](int64_t b0, int64_t b1, int) {
    for (int64_t b = b0; b < b1; ++b) {
      int64_t n = 0;
      for (int64_t i = b * kBlock; i < std::min<int64_t>((b + 1) * kBlock, static_cast<int64_t>(n_cells)); ++i)
        n += looks[static_cast<size_t>(i)];
      offsets[static_cast<size_t>(b) + 1] = n;
    }
  });
  for (int64_t b = 0; b < n_blocks; ++b) offsets[static_cast<size_t>(b) + 1] += offsets[static_cast<size_t>(b)];
  const int64_t n_points = offsets.back();
  const uint64_t seed = (static_cast<uint64_t>(rng.next_u32()) << 32) | rng.next_u32();
  std::vector<uint32_t> cells(static_cast<size_t>(n_points));
  std::vector<float> xyz(static_cast<size_t>(3 * n_points)), sigma(static_cast<size_t>(n_points));
  parallel_for(n_blocks, 1, [&](int64_t b0, int64_t b1, int) {
    for (int64_t b = b0; b < b1; ++b) {
      Pcg32 points(seed, static_cast<uint64_t>(b));
      int64_t k = offsets[static_cast<size_t>(b)];
      for (int64_t i = b * kBlock; i < std::min<int64_t>((b + 1) * kBlock, static_cast<int64_t>(n_cells)); ++i)
        for (int l = 0; l < looks[static_cast<size_t>(i)]; ++l, ++k) {
          const auto c = static_cast<size_t>(i);
          const size_t x = c % m_res, y = (c / m_res) % m_res, z = c / (m_res * m_res);
          const float ux = static_cast<float>(x) + points.next_float();
          const float uy = static_cast<float>(y) + points.next_float();
          const float uz = static_cast<float>(z) + points.next_float();
          const Vec3f p = m_options.box.min + Vec3f(ux, uy, uz) * m_cell;
          cells[static_cast<size_t>(k)] = static_cast<uint32_t>(c);
          xyz[static_cast<size_t>(3 * k)] = p.x;
          xyz[static_cast<size_t>(3 * k + 1)] = p.y;
          xyz[static_cast<size_t>(3 * k + 2)] = p.z;
        }
    }
  });
  density(xyz.data(), n_points, sigma.data());
  // Decay every cell, then raise the cells looked at (a cell listed twice keeps the max); each
  // block's cells and list entries are its own.
  parallel_for(n_blocks, 1, [&](int64_t b0, int64_t b1, int) {
    for (int64_t b = b0; b < b1; ++b) {
      for (int64_t i = b * kBlock; i < std::min<int64_t>((b + 1) * kBlock, static_cast<int64_t>(n_cells)); ++i)
        m_density[static_cast<size_t>(i)] *= m_options.decay;
      for (int64_t k = offsets[static_cast<size_t>(b)]; k < offsets[static_cast<size_t>(b) + 1]; ++k) {
        const float sk = sigma[static_cast<size_t>(k)];
        const float s = std::isfinite(sk) ? sk : 0.f;  // NaN density never occupies
        float& d = m_density[cells[static_cast<size_t>(k)]];
        d = std::max(d, s);
      }
    }
  });
  ++m_updates;
  rebuild_bitfield();
}

void OccupancyGrid::set_state(const std::vector<float>& densities, int updates) {
  if (densities.size() != m_density.size())
    throw Error(format("occupancy grid state has {} cells, this grid {}", densities.size(),
                       m_density.size()));
  if (updates < 0) throw Error("occupancy grid state has a negative update count");
  for (size_t i = 0; i < densities.size(); ++i)
    m_density[i] = std::isfinite(densities[i]) && densities[i] > 0 ? densities[i] : 0.f;
  m_updates = updates;
  rebuild_bitfield();
}

void OccupancyGrid::rebuild_bitfield() {
  const size_t n_cells = m_density.size();
  const int64_t res = static_cast<int64_t>(m_res), slab = res * res;
  // instant-ngp's rule: the threshold is at most the mean density, so a field that is faint
  // everywhere (an untrained model) keeps its denser half instead of losing every cell and,
  // with it, every sample and gradient. The mean sums z-slabs in order: the same for any
  // thread count.
  std::vector<double> slab_sums(static_cast<size_t>(res), 0.0);
  parallel_for(res, 1, [&](int64_t z0, int64_t z1, int) {
    for (int64_t z = z0; z < z1; ++z) {
      double sum = 0;
      for (int64_t i = z * slab; i < (z + 1) * slab; ++i) sum += m_density[static_cast<size_t>(i)];
      slab_sums[static_cast<size_t>(z)] = sum;
    }
  });
  double mean = 0;
  for (double sum : slab_sums) mean += sum;
  mean /= static_cast<double>(n_cells);
  const float threshold = std::min(m_options.threshold, static_cast<float>(mean));
  // Occupied cells, one byte each, then (with `dilate`) the 3x3x3 dilation as three passes of
  // 3-cell dilations along x, y and z; each pass reads the previous one's array and writes its
  // own z-slabs only.
  std::vector<uint8_t> a(n_cells), b(m_options.dilate ? n_cells : 0);
  parallel_for(res, 1, [&](int64_t z0, int64_t z1, int) {
    for (int64_t i = z0 * slab; i < z1 * slab; ++i) {
      const float d = m_density[static_cast<size_t>(i)];
      a[static_cast<size_t>(i)] = d > 0 && d >= threshold;
    }
  });
  if (m_options.dilate) {
    // Along axis `stride` (1: x, res: y, slab: z): out[i] = in[i - s] | in[i] | in[i + s] within
    // the grid.
    auto dilate = [&](const std::vector<uint8_t>& in, std::vector<uint8_t>& out, int64_t stride) {
      parallel_for(res, 1, [&](int64_t z0, int64_t z1, int) {
        for (int64_t z = z0; z < z1; ++z)
          for (int64_t y = 0; y < res; ++y)
            for (int64_t x = 0; x < res; ++x) {
              const int64_t i = z * slab + y * res + x;
              const int64_t c = stride == 1 ? x : stride == res ? y : z;
              uint8_t v = in[static_cast<size_t>(i)];
              if (c > 0) v |= in[static_cast<size_t>(i - stride)];
              if (c + 1 < res) v |= in[static_cast<size_t>(i + stride)];
              out[static_cast<size_t>(i)] = v;
            }
      });
    };
    dilate(a, b, 1);
    dilate(b, a, res);
    dilate(a, b, slab);
    a.swap(b);
  }
  // Blocks of kBlockCells^3 cells with any occupied cell: the marcher crosses an empty block
  // in one jump instead of cell by cell.
  const int64_t bres = static_cast<int64_t>(m_block_res);
  parallel_for(bres, 1, [&](int64_t bz0, int64_t bz1, int) {
    for (int64_t bz = bz0; bz < bz1; ++bz) {
      uint8_t* blocks = m_blocks.data() + bz * bres * bres;
      std::fill(blocks, blocks + bres * bres, uint8_t{0});
      for (int64_t z = bz * kBlockCells; z < std::min(res, (bz + 1) * kBlockCells); ++z)
        for (int64_t y = 0; y < res; ++y)
          for (int64_t x = 0; x < res; ++x)
            blocks[(y / kBlockCells) * bres + x / kBlockCells] |= a[static_cast<size_t>(z * slab + y * res + x)];
    }
  });
  // Pack: word w holds cells [64 w, 64 w + 64), written by one thread.
  const int64_t n_words = static_cast<int64_t>(m_bits.size());
  parallel_for(n_words, 1 << 10, [&](int64_t w0, int64_t w1, int) {
    for (int64_t w = w0; w < w1; ++w) {
      uint64_t word = 0;
      const int64_t first = 64 * w, last = std::min<int64_t>(first + 64, static_cast<int64_t>(n_cells));
      for (int64_t i = first; i < last; ++i) word |= static_cast<uint64_t>(a[static_cast<size_t>(i)]) << (i - first);
      m_bits[static_cast<size_t>(w)] = word;
    }
  });
}

MarchedSamples OccupancyGrid::march(const float* origins, const float* directions, int64_t n,
                                    const MarchOptions& mo) const {
  MarchedSamples out;
  march(origins, directions, n, mo, out);
  return out;
}

void OccupancyGrid::march(const float* origins, const float* directions, int64_t n,
                          const MarchOptions& mo, MarchedSamples& out) const {
  NR_CHECK_MSG(mo.steps_per_diagonal > 0 && mo.max_samples_per_ray > 0,
               "march: steps_per_diagonal and max_samples_per_ray must be positive");
  // Chunks of rays marched in parallel, each appended to its thread's scratch, then copied in
  // ray order into `out`: the same samples as one serial march, for any thread count.
  constexpr int64_t kRaysPerChunk = 256;
  const int64_t n_chunks = (n + kRaysPerChunk - 1) / kRaysPerChunk;
  std::unique_lock<std::mutex> lock(m_march_scratch.mutex, std::try_to_lock);
  std::vector<MarchScratch> own;
  std::vector<MarchScratch>& scratch = lock.owns_lock() ? m_march_scratch.threads : own;
  if (scratch.size() < static_cast<size_t>(num_threads()))
    scratch.resize(static_cast<size_t>(num_threads()));
  for (MarchScratch& s : scratch) {
    s.positions.clear();
    s.t.clear();
    s.ray_index.clear();
  }
  struct Part {
    int thread = 0;
    int64_t offset = 0, count = 0;  ///< the chunk's samples in its thread's scratch
  };
  std::vector<Part> parts(static_cast<size_t>(n_chunks));
  out.rays.resize(static_cast<size_t>(2 * n));
  parallel_for(n_chunks, 1, [&](int64_t begin, int64_t end, int thread) {
    MarchScratch& s = scratch[static_cast<size_t>(thread)];
    for (int64_t c = begin; c < end; ++c) {
      Part& p = parts[static_cast<size_t>(c)];
      p.thread = thread;
      p.offset = static_cast<int64_t>(s.t.size());
      const int64_t first_ray = c * kRaysPerChunk;
      march_rays(origins, directions, first_ray, std::min(n, first_ray + kRaysPerChunk), mo, s,
                 out.rays.data() + 2 * first_ray);
      p.count = static_cast<int64_t>(s.t.size()) - p.offset;
    }
  });
  std::vector<int64_t> start(static_cast<size_t>(n_chunks) + 1, 0);
  for (int64_t c = 0; c < n_chunks; ++c)
    start[static_cast<size_t>(c) + 1] =
        start[static_cast<size_t>(c)] + parts[static_cast<size_t>(c)].count;
  const auto total = static_cast<size_t>(start.back());
  out.positions.resize(3 * total);
  out.t.resize(total);
  out.dt.resize(total);
  out.ray_index.resize(total);
  const float step = length(m_options.box.diagonal()) / static_cast<float>(mo.steps_per_diagonal);
  parallel_for(n_chunks, 4, [&](int64_t begin, int64_t end, int) {
    for (int64_t c = begin; c < end; ++c) {
      const Part& p = parts[static_cast<size_t>(c)];
      const MarchScratch& s = scratch[static_cast<size_t>(p.thread)];
      const auto from = static_cast<size_t>(p.offset),
                 to = static_cast<size_t>(start[static_cast<size_t>(c)]);
      const auto count = static_cast<size_t>(p.count);
      std::copy_n(s.positions.begin() + static_cast<std::ptrdiff_t>(3 * from), 3 * count,
                  out.positions.begin() + static_cast<std::ptrdiff_t>(3 * to));
      std::copy_n(s.t.begin() + static_cast<std::ptrdiff_t>(from), count,
                  out.t.begin() + static_cast<std::ptrdiff_t>(to));
      std::fill_n(out.dt.begin() + static_cast<std::ptrdiff_t>(to), count, step);
      std::copy_n(s.ray_index.begin() + static_cast<std::ptrdiff_t>(from), count,
                  out.ray_index.begin() + static_cast<std::ptrdiff_t>(to));
      const int64_t shift = start[static_cast<size_t>(c)] - p.offset;
      for (int64_t r = c * kRaysPerChunk; r < std::min(n, (c + 1) * kRaysPerChunk); ++r)
        out.rays[static_cast<size_t>(2 * r)] += shift;
    }
  });
}

void OccupancyGrid::march_rays(const float* origins, const float* directions, int64_t begin,
                               int64_t end, const MarchOptions& mo, MarchScratch& out,
                               int64_t* rays) const {
  const Bounds3f& box = m_options.box;
  const float step = length(box.diagonal()) / static_cast<float>(mo.steps_per_diagonal);
  const int res = static_cast<int>(m_res);
  for (int64_t r = begin; r < end; ++r) {
    const Vec3f o(origins[3 * r], origins[3 * r + 1], origins[3 * r + 2]);
    const Vec3f d(directions[3 * r], directions[3 * r + 1], directions[3 * r + 2]);
    rays[2 * (r - begin)] = static_cast<int64_t>(out.t.size());
    int64_t count = 0;
    float t0 = 0, t1 = 0;
    if (length(d) > 0 && box.intersect(o, d, std::max(0.f, mo.near), kInfinity, &t0, &t1)) {
      // March at t0 + (k + 0.5) step; in an empty cell jump to the first step past its exit.
      // Sample k is at t0 + (k + 0.5) step, computed from k (not summed step by step), so the
      // positions do not depend on how empty space was crossed.
      int64_t k = 0;
      float t = t0 + 0.5f * step;
      while (t < t1 && count < mo.max_samples_per_ray) {
        const Vec3f p = o + d * t;
        const Vec3f u = (p - box.min) / m_cell;
        const int cx = std::clamp(static_cast<int>(std::floor(u.x)), 0, res - 1);
        const int cy = std::clamp(static_cast<int>(std::floor(u.y)), 0, res - 1);
        const int cz = std::clamp(static_cast<int>(std::floor(u.z)), 0, res - 1);
        if (occupied(cx, cy, cz)) {
          out.positions.push_back(p.x);
          out.positions.push_back(p.y);
          out.positions.push_back(p.z);
          out.t.push_back(t);
          out.ray_index.push_back(static_cast<int32_t>(r));
          ++count;
          t = t0 + (static_cast<float>(++k) + 0.5f) * step;
          continue;
        }
        // The ray's exit from this cell, or from its whole block when that is empty: the
        // nearest face ahead on each axis.
        const int b = kBlockCells;
        const bool block_empty = !m_blocks[(static_cast<size_t>(cz / b) * m_block_res + static_cast<size_t>(cy / b)) * m_block_res +
                                           static_cast<size_t>(cx / b)];
        const int span = block_empty ? b : 1;
        float t_exit = t1;
        const int c[3] = {block_empty ? cx / b * b : cx, block_empty ? cy / b * b : cy, block_empty ? cz / b * b : cz};
        for (int a = 0; a < 3; ++a) {
          if (d[a] == 0) continue;
          const float face = box.min[a] + m_cell[a] * static_cast<float>(d[a] > 0 ? c[a] + span : c[a]);
          t_exit = std::min(t_exit, (face - o[a]) / d[a]);
        }
        // Whole steps past the exit, so the sample pattern stays aligned with t0.
        const float skip = std::ceil((std::max(t_exit, t) - t) / step + 1e-4f);
        k += std::max<int64_t>(1, static_cast<int64_t>(skip));
        t = t0 + (static_cast<float>(k) + 0.5f) * step;
      }
    }
    rays[2 * (r - begin) + 1] = count;
  }
}

}  // namespace nrlab::neural
