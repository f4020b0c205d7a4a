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
  // The cells to look at: all during warm-up, later a quarter at random plus every occupied one.
  std::vector<uint32_t> cells;
  const size_t n_cells = m_density.size();
  if (m_updates < m_options.warmup_updates) {
    cells.resize(n_cells);
    for (size_t i = 0; i < n_cells; ++i) cells[i] = static_cast<uint32_t>(i);
  } else {
    for (size_t k = 0; k < n_cells / 4; ++k)
      cells.push_back(rng.uniform_u32(static_cast<uint32_t>(n_cells)));
    for (size_t i = 0; i < n_cells; ++i)
      if ((m_bits[i >> 6] >> (i & 63)) & 1) cells.push_back(static_cast<uint32_t>(i));
  }
  std::vector<float> xyz(cells.size() * 3), sigma(cells.size());
  for (size_t k = 0; k < cells.size(); ++k) {
    const size_t i = cells[k];
    const size_t x = i % m_res, y = (i / m_res) % m_res, z = i / (m_res * m_res);
    const Vec3f u(static_cast<float>(x) + rng.next_float(), static_cast<float>(y) + rng.next_float(),
                  static_cast<float>(z) + rng.next_float());
    const Vec3f p = m_options.box.min + u * m_cell;
    xyz[3 * k] = p.x;
    xyz[3 * k + 1] = p.y;
    xyz[3 * k + 2] = p.z;
  }
  density(xyz.data(), static_cast<int64_t>(cells.size()), sigma.data());
  // Decay everything once, then raise the cells looked at (a cell listed twice keeps the max).
  for (float& d : m_density) d *= m_options.decay;
  for (size_t k = 0; k < cells.size(); ++k) {
    const float s = std::isfinite(sigma[k]) ? sigma[k] : 0.f;  // NaN density never occupies
    m_density[cells[k]] = std::max(m_density[cells[k]], s);
  }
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
  std::fill(m_bits.begin(), m_bits.end(), 0);
  // instant-ngp's rule: the threshold is at most the mean density, so a field that is faint
  // everywhere (an untrained model) keeps its denser half instead of losing every cell and,
  // with it, every sample and gradient.
  double mean = 0;
  for (float d : m_density) mean += d;
  mean /= static_cast<double>(m_density.size());
  const float threshold = std::min(m_options.threshold, static_cast<float>(mean));
  const int r = static_cast<int>(m_res);
  auto set = [&](int x, int y, int z) {
    const size_t i = index(x, y, z);
    m_bits[i >> 6] |= uint64_t{1} << (i & 63);
  };
  for (int z = 0; z < r; ++z)
    for (int y = 0; y < r; ++y)
      for (int x = 0; x < r; ++x) {
        const float d = m_density[index(x, y, z)];
        if (!(d > 0 && d >= threshold)) continue;
        if (!m_options.dilate) {
          set(x, y, z);
          continue;
        }
        for (int dz = std::max(0, z - 1); dz <= std::min(r - 1, z + 1); ++dz)
          for (int dy = std::max(0, y - 1); dy <= std::min(r - 1, y + 1); ++dy)
            for (int dx = std::max(0, x - 1); dx <= std::min(r - 1, x + 1); ++dx) set(dx, dy, dz);
      }
}

MarchedSamples OccupancyGrid::march(const float* origins, const float* directions, int64_t n,
                                    const MarchOptions& mo) const {
  NR_CHECK_MSG(mo.steps_per_diagonal > 0 && mo.max_samples_per_ray > 0,
               "march: steps_per_diagonal and max_samples_per_ray must be positive");
  // Chunks of rays marched in parallel, then joined in ray order: the same samples as one
  // serial march, for any thread count.
  constexpr int64_t kRaysPerChunk = 256;
  const int64_t n_chunks = (n + kRaysPerChunk - 1) / kRaysPerChunk;
  std::vector<MarchedSamples> parts(static_cast<size_t>(n_chunks));
  parallel_for(n_chunks, 1, [&](int64_t begin, int64_t end, int) {
    for (int64_t c = begin; c < end; ++c)
      march_rays(origins, directions, c * kRaysPerChunk, std::min(n, (c + 1) * kRaysPerChunk), mo,
                 parts[static_cast<size_t>(c)]);
  });
  MarchedSamples out;
  out.rays.resize(static_cast<size_t>(2 * n));
  int64_t total = 0;
  for (const MarchedSamples& p : parts) total += p.size();
  out.positions.reserve(static_cast<size_t>(3 * total));
  out.t.reserve(static_cast<size_t>(total));
  out.dt.reserve(static_cast<size_t>(total));
  out.ray_index.reserve(static_cast<size_t>(total));
  for (int64_t c = 0; c < n_chunks; ++c) {
    const MarchedSamples& p = parts[static_cast<size_t>(c)];
    const int64_t offset = out.size(), first_ray = c * kRaysPerChunk;
    for (size_t i = 0; i < p.rays.size() / 2; ++i) {
      out.rays[static_cast<size_t>(2 * first_ray) + 2 * i] = p.rays[2 * i] + offset;
      out.rays[static_cast<size_t>(2 * first_ray) + 2 * i + 1] = p.rays[2 * i + 1];
    }
    out.positions.insert(out.positions.end(), p.positions.begin(), p.positions.end());
    out.t.insert(out.t.end(), p.t.begin(), p.t.end());
    out.dt.insert(out.dt.end(), p.dt.begin(), p.dt.end());
    out.ray_index.insert(out.ray_index.end(), p.ray_index.begin(), p.ray_index.end());
  }
  return out;
}

void OccupancyGrid::march_rays(const float* origins, const float* directions, int64_t begin,
                               int64_t end, const MarchOptions& mo, MarchedSamples& out) const {
  out.rays.resize(static_cast<size_t>(2 * (end - begin)));
  const Bounds3f& box = m_options.box;
  const float step = length(box.diagonal()) / static_cast<float>(mo.steps_per_diagonal);
  const int res = static_cast<int>(m_res);
  for (int64_t r = begin; r < end; ++r) {
    const Vec3f o(origins[3 * r], origins[3 * r + 1], origins[3 * r + 2]);
    const Vec3f d(directions[3 * r], directions[3 * r + 1], directions[3 * r + 2]);
    out.rays[static_cast<size_t>(2 * (r - begin))] = out.size();
    int64_t count = 0;
    float t0 = 0, t1 = 0;
    if (length(d) > 0 && box.intersect(o, d, std::max(0.f, mo.near), kInfinity, &t0, &t1)) {
      // March at t0 + (k + 0.5) step; in an empty cell jump to the first step past its exit.
      float t = t0 + 0.5f * step;
      while (t < t1 && count < mo.max_samples_per_ray) {
        const Vec3f p = o + d * t;
        const Vec3f u = (p - box.min) / m_cell;
        const int cx = std::clamp(static_cast<int>(std::floor(u.x)), 0, res - 1);
        const int cy = std::clamp(static_cast<int>(std::floor(u.y)), 0, res - 1);
        const int cz = std::clamp(static_cast<int>(std::floor(u.z)), 0, res - 1);
        if (occupied(cx, cy, cz)) {
          out.positions.insert(out.positions.end(), {p.x, p.y, p.z});
          out.t.push_back(t);
          out.dt.push_back(step);
          out.ray_index.push_back(static_cast<int32_t>(r));
          ++count;
          t += step;
          continue;
        }
        // The ray's exit from this cell: the nearest cell face ahead on each axis.
        float t_exit = t1;
        const int c[3] = {cx, cy, cz};
        for (int a = 0; a < 3; ++a) {
          if (d[a] == 0) continue;
          const float face = box.min[a] + m_cell[a] * static_cast<float>(d[a] > 0 ? c[a] + 1 : c[a]);
          t_exit = std::min(t_exit, (face - o[a]) / d[a]);
        }
        // Whole steps past the exit, so the sample pattern stays aligned with t0.
        const float k = std::ceil((std::max(t_exit, t) - t) / step + 1e-4f);
        t += std::max(1.f, k) * step;
      }
    }
    out.rays[static_cast<size_t>(2 * (r - begin) + 1)] = count;
  }
}

}  // namespace nrlab::neural
