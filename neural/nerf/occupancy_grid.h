// instant-ngp's occupancy grid and ray marcher, for NeRF's empty-space skipping: a cubic grid
// over the scene box holds an exponential moving average of the density per cell (updated from
// the density field at a random point of each cell: every cell during warm-up, then a random
// subset plus the occupied ones), thresholded into a bitfield (1 bit per cell); the marcher steps along each ray
// inside the box with a fixed step, skips empty cells with a DDA to the next cell boundary (or
// the next 8^3-cell block boundary when the whole block is empty), and
// emits packed samples (contiguous per ray, front to back) for volume_rendering.h.
//
// Culling must never remove a cell the surface passes through: a point sample per cell can miss
// a thin shell, so the bitfield is dilated by one cell (`dilate`), which keeps every cell next
// to one where density was seen.
#pragma once

#include <cstdint>
#include <functional>
#include <mutex>
#include <vector>

#include "core/base/default_init_allocator.h"
#include "core/math/bounds.h"
#include "core/math/vector.h"
#include "core/sampling/pcg32.h"

namespace nrlab::neural {

struct OccupancyGridOptions {
  int resolution = 128;         ///< cells per axis
  Bounds3f box{Vec3f(-1.f), Vec3f(1.f)};  ///< the scene box the grid covers
  float decay = 0.95f;          ///< EMA: density = max(density * decay, new density)
  /// A cell is occupied when its density reaches min(threshold, the mean density) (and is > 0).
  float threshold = 0.01f;
  int warmup_updates = 16;      ///< updates that evaluate every cell
  bool dilate = true;           ///< also mark the 26 neighbours of occupied cells

  /// Throws Error naming the bad value (what the grid's constructor checks).
  void validate() const;
};

/// Evaluates the density at `n` points (xyz interleaved) into `sigma`.
using DensityFn = std::function<void(const float* xyz, int64_t n, float* sigma)>;

struct MarchOptions {
  int steps_per_diagonal = 1024;  ///< the step is the box diagonal / this
  int max_samples_per_ray = 1024;
  float near = 0.f;               ///< rays start no closer than this
};

/// Packed samples of a batch of rays.
struct MarchedSamples {
  UninitVector<float> positions;    ///< [N, 3]
  UninitVector<float> t, dt;        ///< [N] sample positions along the ray and segment lengths
  std::vector<int64_t> rays;        ///< [R, 2]: first sample, count
  UninitVector<int32_t> ray_index;  ///< [N]: the ray of each sample
  int64_t size() const { return static_cast<int64_t>(t.size()); }
};

class OccupancyGrid {
 public:
  explicit OccupancyGrid(const OccupancyGridOptions& options = {});

  /// One update from the density field; `rng` picks the points (and, after warm-up, the cells).
  void update(const DensityFn& density, Pcg32& rng);

  bool occupied(int x, int y, int z) const;
  /// Whether the cell containing p is occupied (false outside the box).
  bool occupied_at(const Vec3f& p) const;
  int64_t occupied_count() const;
  int64_t cell_count() const { return static_cast<int64_t>(m_density.size()); }
  float density(int x, int y, int z) const { return m_density[index(x, y, z)]; }
  int updates() const { return m_updates; }
  /// The EMA densities in cell index order (x fastest), for checkpoints.
  const std::vector<float>& densities() const { return m_density; }
  /// Restores densities() and the update count (a checkpoint); throws Error on a size mismatch.
  void set_state(const std::vector<float>& densities, int updates);
  const OccupancyGridOptions& options() const { return m_options; }

  /// Marches `n` rays (origins and unit directions interleaved xyz) through occupied cells, in
  /// parallel chunks of rays (the same samples for any thread count).
  MarchedSamples march(const float* origins, const float* directions, int64_t n,
                       const MarchOptions& options = {}) const;
  /// march() into `out`, whose buffers are reused (a caller marching every step keeps one:
  /// fresh pages cost a page fault each, about 17 us per 4 KiB on the development VMs).
  void march(const float* origins, const float* directions, int64_t n, const MarchOptions& options,
             MarchedSamples& out) const;

 private:
  /// One thread's samples of the chunks it marched (kept between calls, like `out` above).
  struct MarchScratch {
    std::vector<float> positions, t;
    std::vector<int32_t> ray_index;
  };
  /// The scratch of one march() at a time (a concurrent call allocates its own); copying a
  /// grid does not copy it.
  struct MarchScratchCache {
    MarchScratchCache() = default;
    MarchScratchCache(const MarchScratchCache&) {}
    MarchScratchCache& operator=(const MarchScratchCache&) { return *this; }
    std::mutex mutex;
    std::vector<MarchScratch> threads;
  };
  /// Rays [begin, end) appended to `out`; rays[2 r] (first sample, relative to `out`) and
  /// rays[2 r + 1] (count) for each of them.
  void march_rays(const float* origins, const float* directions, int64_t begin, int64_t end,
                  const MarchOptions& options, MarchScratch& out, int64_t* rays) const;
  size_t index(int x, int y, int z) const {
    return (static_cast<size_t>(z) * m_res + static_cast<size_t>(y)) * m_res + static_cast<size_t>(x);
  }
  void rebuild_bitfield();

  static constexpr int kBlockCells = 8;  ///< cells per axis of a block the marcher may skip whole

  OccupancyGridOptions m_options;
  size_t m_res;
  size_t m_block_res;              ///< blocks per axis (the last ones may be partial)
  std::vector<uint8_t> m_blocks;   ///< 1 where a block holds an occupied cell
  Vec3f m_cell;  ///< cell size per axis
  std::vector<float> m_density;
  std::vector<uint64_t> m_bits;  ///< the bitfield: one bit per cell, cell index order
  int m_updates = 0;
  mutable MarchScratchCache m_march_scratch;
};

}  // namespace nrlab::neural
