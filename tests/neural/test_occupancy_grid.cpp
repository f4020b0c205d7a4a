// The occupancy grid and ray marcher on a known sphere: no cell the sphere's surface passes
// through is ever culled, empty space is (most of the box), marched samples lie in occupied
// cells in front-to-back order and never skip the surface, rays that miss the box get none,
// and a NaN density never marks a cell.
#include <algorithm>
#include <cmath>

#include "core/base/error.h"
#include "core/base/parallel.h"
#include "neural/nerf/occupancy_grid.h"
#include "tests/testing/testing.h"

namespace nrlab::neural {
namespace {

const Vec3f kCenter(0.1f, -0.05f, 0.02f);
constexpr float kRadius = 0.6f;

/// A solid sphere of density 50.
void sphere_density(const float* xyz, int64_t n, float* sigma) {
  for (int64_t i = 0; i < n; ++i) {
    Vec3f p(xyz[3 * i], xyz[3 * i + 1], xyz[3 * i + 2]);
    sigma[i] = length(p - kCenter) < kRadius ? 50.f : 0.f;
  }
}

/// Whether the sphere's surface passes through cell (x, y, z) of a grid over [-1, 1]^3.
bool surface_in_cell(int x, int y, int z, int res) {
  const float s = 2.f / static_cast<float>(res);
  const Vec3f lo(-1 + s * static_cast<float>(x), -1 + s * static_cast<float>(y), -1 + s * static_cast<float>(z));
  const Vec3f hi = lo + Vec3f(s);
  // Nearest and farthest points of the cell from the centre.
  Vec3f near_p = max(lo, min(kCenter, hi));
  float far_d = 0;
  for (int corner = 0; corner < 8; ++corner) {
    Vec3f c((corner & 1) ? hi.x : lo.x, (corner & 2) ? hi.y : lo.y, (corner & 4) ? hi.z : lo.z);
    far_d = std::max(far_d, length(c - kCenter));
  }
  return length(near_p - kCenter) <= kRadius && far_d >= kRadius;
}

OccupancyGridOptions options(int res) {
  OccupancyGridOptions o;
  o.resolution = res;
  o.warmup_updates = 2;
  return o;
}

TEST(OccupancyGrid, NeverCullsTheSurfaceOfAKnownSphere) {
  const int res = 32;
  OccupancyGrid grid(options(res));
  EXPECT_EQ(grid.occupied_count(), grid.cell_count()) << "nothing is skipped before an update";
  Pcg32 rng(1, 2);
  int surface_cells = 0;
  for (int update = 0; update < 30; ++update) {
    grid.update(sphere_density, rng);
    for (int z = 0; z < res; ++z)
      for (int y = 0; y < res; ++y)
        for (int x = 0; x < res; ++x)
          if (surface_in_cell(x, y, z, res)) {
            if (update == 0) ++surface_cells;
            ASSERT_TRUE(grid.occupied(x, y, z))
                << "surface cell (" << x << ", " << y << ", " << z << ") culled after update " << update;
          }
  }
  EXPECT_GT(surface_cells, 1000);
  // Empty space is culled: the sphere fills 0.9 / 8 of the box; with the surface's cells and
  // the dilation well under a third of the cells remain.
  EXPECT_LT(grid.occupied_count(), grid.cell_count() / 3);
  EXPECT_FALSE(grid.occupied_at(Vec3f(0.95f, 0.95f, 0.95f)));
  EXPECT_TRUE(grid.occupied_at(kCenter));
  EXPECT_FALSE(grid.occupied_at(Vec3f(3.f, 0.f, 0.f))) << "outside the box";
}

/// n rays from a sphere of radius 3 towards random points of [-0.8, 0.8]^3 (some miss the
/// sphere), origins and directions interleaved xyz.
void random_rays(int n, uint64_t seed, std::vector<float>& o, std::vector<float>& d) {
  o.resize(3 * static_cast<size_t>(n));
  d.resize(3 * static_cast<size_t>(n));
  Pcg32 pick(seed, seed + 1);
  for (int r = 0; r < n; ++r) {
    Vec3f origin(pick.next_float() * 2 - 1, pick.next_float() * 2 - 1, pick.next_float() * 2 - 1);
    origin = normalize(origin) * 3.f;
    Vec3f target(pick.next_float() * 1.6f - 0.8f, pick.next_float() * 1.6f - 0.8f, pick.next_float() * 1.6f - 0.8f);
    Vec3f dir = normalize(target - origin);
    for (int a = 0; a < 3; ++a) {
      o[3 * r + a] = origin[a];
      d[3 * r + a] = dir[a];
    }
  }
}

/// A 32^3 grid after `updates` updates from the sphere (warm-up included).
OccupancyGrid sphere_grid(int updates) {
  OccupancyGrid grid(options(32));
  Pcg32 rng(3, 4);
  for (int i = 0; i < updates; ++i) grid.update(sphere_density, rng);
  return grid;
}

TEST(OccupancyGrid, MarchingSkipsEmptySpaceButNeverTheSurface) {
  const OccupancyGrid grid = sphere_grid(5);
  const int n = 400;
  std::vector<float> o, d;
  random_rays(n, 5, o, d);
  MarchOptions mo;
  mo.steps_per_diagonal = 256;
  MarchedSamples s = grid.march(o.data(), d.data(), n, mo);
  const float step = length(Vec3f(2.f)) / 256;
  int hits = 0;
  int64_t total = 0, full = 0;
  for (int r = 0; r < n; ++r) {
    const int64_t first = s.rays[2 * r], count = s.rays[2 * r + 1];
    total += count;
    const Vec3f origin(o[3 * r], o[3 * r + 1], o[3 * r + 2]), dir(d[3 * r], d[3 * r + 1], d[3 * r + 2]);
    float t0, t1;
    ASSERT_TRUE(Bounds3f(Vec3f(-1.f), Vec3f(1.f)).intersect(origin, dir, 0, kInfinity, &t0, &t1));
    full += static_cast<int64_t>((t1 - t0) / step);
    for (int64_t k = 0; k < count; ++k) {
      const int64_t i = first + k;
      EXPECT_EQ(s.ray_index[static_cast<size_t>(i)], r);
      EXPECT_FLOAT_EQ(s.dt[static_cast<size_t>(i)], step);
      if (k > 0) {
        EXPECT_GT(s.t[static_cast<size_t>(i)], s.t[static_cast<size_t>(i - 1)]);
      }
      Vec3f p(s.positions[3 * i], s.positions[3 * i + 1], s.positions[3 * i + 2]);
      EXPECT_TRUE(grid.occupied_at(p)) << "a sample in a culled cell";
    }
    // Where the ray enters the sphere, a sample lies within one step.
    const Vec3f oc = origin - kCenter;
    const float b = dot(oc, dir), c = dot(oc, oc) - kRadius * kRadius, disc = b * b - c;
    if (disc > 0) {
      ++hits;
      const float t_hit = -b - std::sqrt(disc);
      float best = kInfinity;
      for (int64_t k = 0; k < count; ++k) best = std::min(best, std::abs(s.t[static_cast<size_t>(first + k)] - t_hit));
      EXPECT_LE(best, step) << "ray " << r << " skipped the surface";
    }
  }
  EXPECT_GT(hits, 100);
  EXPECT_LT(hits, n);
  EXPECT_LT(total, full / 2) << "empty space is skipped";

  // Rays that miss the box, or a zero direction, get no samples.
  const float miss_o[6] = {0, 5, 0, 5, 5, 5}, miss_d[6] = {1, 0, 0, 0, 0, 0};
  MarchedSamples m = grid.march(miss_o, miss_d, 2, mo);
  EXPECT_EQ(m.size(), 0);
  EXPECT_EQ(m.rays[1], 0);
  EXPECT_EQ(m.rays[3], 0);
}

TEST(OccupancyGrid, ParallelMarchingGivesTheSamplesOfOneRayAtATime) {
  // Enough rays for many parallel chunks: the joined result must equal marching each ray on
  // its own (offsets, ray indices, positions), with 1 and 2 threads.
  const OccupancyGrid grid = sphere_grid(3);
  const int n = 1500;
  std::vector<float> o, d;
  random_rays(n, 7, o, d);
  MarchOptions mo;
  mo.steps_per_diagonal = 256;
  const int saved = num_threads();
  for (int threads : {1, 2}) {
    set_num_threads(threads);
    const MarchedSamples all = grid.march(o.data(), d.data(), n, mo);
    int64_t expected_first = 0;
    int64_t nonempty = 0;
    for (int r = 0; r < n; ++r) {
      const MarchedSamples one = grid.march(&o[3 * r], &d[3 * r], 1, mo);
      ASSERT_EQ(all.rays[2 * r], expected_first) << "ray " << r;
      ASSERT_EQ(all.rays[2 * r + 1], one.size()) << "ray " << r;
      for (int64_t k = 0; k < one.size(); ++k) {
        const size_t i = static_cast<size_t>(expected_first + k);
        ASSERT_EQ(all.ray_index[i], r);
        ASSERT_EQ(all.t[i], one.t[static_cast<size_t>(k)]);
        ASSERT_EQ(all.dt[i], one.dt[static_cast<size_t>(k)]);
        for (int a = 0; a < 3; ++a) ASSERT_EQ(all.positions[3 * i + a], one.positions[3 * static_cast<size_t>(k) + a]);
      }
      expected_first += one.size();
      nonempty += one.size() > 0;
    }
    EXPECT_EQ(all.size(), expected_first);
    EXPECT_GT(nonempty, n / 4);
  }
  set_num_threads(saved);
}

TEST(OccupancyGrid, MarchingIntoAReusedBufferGivesTheSameSamples) {
  // march(..., out) reuses out's buffers and the grid's per-thread scratch: a large batch, then
  // a smaller one, then the large one again, each equal to a fresh march() of the same rays.
  const OccupancyGrid grid = sphere_grid(3);
  std::vector<float> o, d;
  random_rays(1500, 11, o, d);
  MarchOptions mo;
  mo.steps_per_diagonal = 256;
  MarchedSamples reused;
  for (int n : {1500, 300, 1500}) {
    SCOPED_TRACE(n);
    grid.march(o.data(), d.data(), n, mo, reused);
    const MarchedSamples fresh = grid.march(o.data(), d.data(), n, mo);
    ASSERT_GT(fresh.size(), 0);
    EXPECT_EQ(reused.rays, fresh.rays);
    EXPECT_TRUE(std::equal(reused.t.begin(), reused.t.end(), fresh.t.begin(), fresh.t.end()));
    EXPECT_TRUE(std::equal(reused.dt.begin(), reused.dt.end(), fresh.dt.begin(), fresh.dt.end()));
    EXPECT_TRUE(std::equal(reused.positions.begin(), reused.positions.end(),
                           fresh.positions.begin(), fresh.positions.end()));
    EXPECT_TRUE(std::equal(reused.ray_index.begin(), reused.ray_index.end(),
                           fresh.ray_index.begin(), fresh.ray_index.end()));
  }
}

TEST(OccupancyGrid, BeforeAnyUpdateEveryStepIsSampledAndNaNNeverOccupies) {
  OccupancyGrid grid(options(8));
  const float o[3] = {-2, 0.1f, 0.2f}, d[3] = {1, 0, 0};
  MarchOptions mo;
  mo.steps_per_diagonal = 64;
  MarchedSamples s = grid.march(o, d, 1, mo);
  const float step = length(Vec3f(2.f)) / 64;
  EXPECT_NEAR(static_cast<float>(s.rays[1]), 2.f / step, 1.f);
  mo.max_samples_per_ray = 5;
  EXPECT_EQ(grid.march(o, d, 1, mo).rays[1], 5);
  Pcg32 rng(7, 8);
  grid.update([](const float*, int64_t n, float* sigma) {
    for (int64_t i = 0; i < n; ++i) sigma[i] = std::nanf("");
  }, rng);
  EXPECT_EQ(grid.occupied_count(), 0);
  NR_EXPECT_THROW_MSG(OccupancyGrid(options(0)), Error, "resolution");
}

TEST(OccupancyGrid, ARestoredStateGivesTheSameBitfield) {
  OccupancyGrid grid(options(16));
  Pcg32 rng(3, 4);
  for (int i = 0; i < 3; ++i) grid.update(sphere_density, rng);
  OccupancyGrid copy(options(16));
  copy.set_state(grid.densities(), grid.updates());
  EXPECT_EQ(copy.updates(), 3);
  EXPECT_GT(copy.occupied_count(), 0);
  for (int z = 0; z < 16; ++z)
    for (int y = 0; y < 16; ++y)
      for (int x = 0; x < 16; ++x) ASSERT_EQ(copy.occupied(x, y, z), grid.occupied(x, y, z));
  // Wrong sizes are refused; NaN and negative densities restore as empty cells.
  NR_EXPECT_THROW_MSG(copy.set_state(std::vector<float>(10, 1.f), 1), Error, "cells");
  std::vector<float> bad(16 * 16 * 16, std::nanf(""));
  bad[0] = -1.f;
  copy.set_state(bad, 1);
  EXPECT_EQ(copy.occupied_count(), 0);
}


TEST(OccupancyGrid, TheBitfieldIsTheDilatedThresholdOfTheDensities) {
  // Against the definition, cell by cell: occupied exactly when a cell within one step on every
  // axis (itself included) has a density > 0 and >= min(threshold, mean). Random sparse
  // densities on resolutions that do and do not fill whole 64-bit words, with and without
  // dilation.
  for (int res : {5, 13, 16}) {
    for (bool dilate : {true, false}) {
      OccupancyGridOptions o = options(res);
      o.dilate = dilate;
      o.threshold = 0.5f;
      OccupancyGrid grid(o);
      Pcg32 rng(static_cast<uint64_t>(res), 9);
      std::vector<float> d(static_cast<size_t>(res * res * res));
      // Dense cells (1) in 0.5% of the grid, faint ones (0.004, below the mean) in 2%.
      for (float& v : d) v = rng.next_float() < 0.005f ? 1.f : (rng.next_float() < 0.02f ? 0.004f : 0.f);
      d[0] = 2.f;  // a corner cell: its dilation stops at the grid's faces
      grid.set_state(d, 5);
      double mean = 0;
      for (float v : d) mean += v;
      mean /= static_cast<double>(d.size());
      const float threshold = std::min(0.5f, static_cast<float>(mean));
      auto dense = [&](int x, int y, int z) {
        if (x < 0 || y < 0 || z < 0 || x >= res || y >= res || z >= res) return false;
        const float v = d[static_cast<size_t>((z * res + y) * res + x)];
        return v > 0 && v >= threshold;
      };
      int64_t occupied = 0;
      for (int z = 0; z < res; ++z)
        for (int y = 0; y < res; ++y)
          for (int x = 0; x < res; ++x) {
            bool expected = dense(x, y, z);
            if (dilate)
              for (int dz = -1; dz <= 1; ++dz)
                for (int dy = -1; dy <= 1; ++dy)
                  for (int dx = -1; dx <= 1; ++dx) expected |= dense(x + dx, y + dy, z + dz);
            ASSERT_EQ(grid.occupied(x, y, z), expected) << res << " " << dilate << " " << x << "," << y << "," << z;
            occupied += expected;
          }
      EXPECT_EQ(grid.occupied_count(), occupied);
      EXPECT_GT(occupied, 0);
      EXPECT_LT(occupied, grid.cell_count());
    }
  }
}

TEST(OccupancyGrid, UpdatesLookAtTheRightCellsTheSameWayOnAnyThreadCount) {
  // During warm-up every cell is looked at once; later every occupied cell and a quarter of the
  // cells drawn at random, each at a point inside it. Two grids updated on 1 and 2 threads from
  // the same stream end with the same densities, bit for bit.
  const int res = 24;
  std::vector<std::vector<float>> densities;
  for (int threads : {1, 2}) {
    set_num_threads(threads);
    OccupancyGrid grid(options(res));
    Pcg32 rng(11, 12);
    for (int u = 0; u < 4; ++u) {
      const int64_t occupied_before = grid.occupied_count();
      int64_t looked = 0;
      bool inside = true;
      grid.update([&](const float* xyz, int64_t n, float* sigma) {
        looked = n;
        for (int64_t i = 0; i < n; ++i) inside &= grid.options().box.contains(Vec3f(xyz[3 * i], xyz[3 * i + 1], xyz[3 * i + 2]));
        sphere_density(xyz, n, sigma);
      }, rng);
      EXPECT_TRUE(inside);
      if (u < 2)
        EXPECT_EQ(looked, grid.cell_count()) << "warm-up looks at every cell";
      else
        EXPECT_EQ(looked, occupied_before + grid.cell_count() / 4);
    }
    densities.push_back(grid.densities());
  }
  set_num_threads(0);
  EXPECT_EQ(densities[0], densities[1]);
}

}  // namespace
}  // namespace nrlab::neural
