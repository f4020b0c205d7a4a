// The hash-grid encoding: layout and hash against hand-computed values, fused loops against the
// plain-LibTorch reference (values and both gradients) on random configs mixing dense and
// hashed levels in 2, 3 and 4 dimensions, finite differences in float64, inputs on and outside
// the unit cube (guard regions catch out-of-bounds reads and writes), determinism and thread
// counts, config errors and documentation.
// nrlab-test-labels: unit
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <limits>
#include <regex>
#include <set>

#include "core/base/error.h"
#include "core/base/parallel.h"
#include "core/sampling/pcg32.h"
#include "neural/encoding/hashgrid.h"
#include "neural/encoding/hashgrid_reference.h"
#include "tests/neural/gradcheck.h"
#include "tests/testing/testing.h"

namespace nrlab::neural {
namespace {

Config yaml(const std::string& text) {
  return Config::parse(text, "<test>", "encoding");
}

struct Case {
  int dims, features, levels, log2_t, base;
  float b;
  HashGridInterpolation interp;
};

std::string describe(const Case& c) {
  return format("D={} F={} L={} T=2^{} base={} b={} {}", c.dims, c.features, c.levels, c.log2_t,
                c.base, c.b, c.interp == HashGridInterpolation::Smoothstep ? "smooth" : "linear");
}

c10::intrusive_ptr<HashGridLayoutHolder> holder_for(const Case& c) {
  return c10::make_intrusive<HashGridLayoutHolder>(
      make_hashgrid_layout(c.dims, c.features, c.levels, c.log2_t, c.base, c.b, c.interp));
}

/// Random configs with both dense and hashed levels (small T so that fine levels hash).
std::vector<Case> random_cases() {
  std::vector<Case> cases;
  Pcg32 rng(7, 1);
  const int dims[] = {2, 3, 4, 3, 2, 3, 4, 3, 3, 2, 3, 4};
  const int features[] = {1, 2, 4, 8};
  for (int i = 0; i < 12; ++i) {
    Case c;
    c.dims = dims[i];
    c.features = features[i % 4];
    c.levels = 2 + static_cast<int>(rng.next_u32() % 6);
    c.log2_t = 8 + static_cast<int>(rng.next_u32() % 6);
    c.base = 2 + static_cast<int>(rng.next_u32() % 12);
    c.b = 1.2f + 0.9f * rng.next_float();
    c.interp = i % 3 == 2 ? HashGridInterpolation::Smoothstep : HashGridInterpolation::Linear;
    cases.push_back(c);
  }
  return cases;
}

/// [n, dims] points: uniform in [0, 1], then rows with the special coordinates 0, 1, 1 - ulp
/// and outside the unit cube (-0.5, 1.5, -1e-3, 1e6, -1e6) in some dimensions.
torch::Tensor test_points(int64_t n, int dims, bool outside = true) {
  torch::manual_seed(static_cast<uint64_t>(n * 31 + dims));
  torch::Tensor x = torch::rand({n, dims}, torch::kFloat32);
  std::vector<float> specials = {0.f, 1.f, std::nextafter(1.f, 0.f), std::nextafter(0.f, 1.f)};
  if (outside) specials.insert(specials.end(), {-0.5f, 1.5f, -1e-3f, 1e6f, -1e6f, 37.25f});
  auto a = x.accessor<float, 2>();
  int64_t row = 0;
  for (float v : specials)
    for (int d = 0; d < dims && row < n; ++d, ++row) {
      a[row][d] = v;
      if (row + 1 < n) a[row + 1][(d + 1) % dims] = v;  // also two coordinates at once
    }
  return x;
}

/// EXPECT |a - b| <= atol + rtol |b| element-wise, atol = band * max|b| (the absolute band
/// near zero, relative to the tensor's scale).
void expect_close(const torch::Tensor& a, const torch::Tensor& b, double rtol, double band,
                  const std::string& what) {
  ASSERT_EQ(a.sizes(), b.sizes()) << what;
  auto ad = a.to(torch::kFloat64).contiguous().view({-1});
  auto bd = b.to(torch::kFloat64).contiguous().view({-1});
  const double atol = band * std::max(1.0, bd.abs().max().item<double>());
  auto bad = ((ad - bd).abs() > atol + rtol * bd.abs()) | (ad.isnan() != bd.isnan());
  const int64_t n_bad = bad.sum().item<int64_t>();
  if (n_bad > 0) {
    const int64_t i = bad.nonzero()[0][0].item<int64_t>();
    ADD_FAILURE() << what << ": " << n_bad << " of " << ad.numel() << " elements differ; first at "
                  << i << ": " << ad[i].item<double>() << " vs " << bd[i].item<double>()
                  << " (atol " << atol << ")";
  }
}

struct Grads {
  torch::Tensor y, dx, dtable;
};

Grads run_fused(const c10::intrusive_ptr<HashGridLayoutHolder>& h, const torch::Tensor& x,
                const torch::Tensor& table, const torch::Tensor& dy) {
  torch::Tensor xr = x.detach().clone().requires_grad_(true);
  torch::Tensor tr = table.detach().clone().requires_grad_(true);
  torch::Tensor y = hashgrid_encode(h, xr, tr);
  (y * dy).sum().backward();
  return {y.detach(), xr.grad(), tr.grad()};
}

Grads run_reference(const HashGridLayout& layout, const torch::Tensor& x,
                    const torch::Tensor& table, const torch::Tensor& dy) {
  torch::Tensor xr = x.detach().clone().requires_grad_(true);
  torch::Tensor tr = table.detach().clone().requires_grad_(true);
  torch::Tensor y = hashgrid_reference_forward(layout, xr, tr);
  (y * dy).sum().backward();
  return {y.detach(), xr.grad(), tr.grad()};
}

torch::Tensor random_table(const HashGridLayout& layout, torch::Dtype dtype = torch::kFloat32) {
  torch::manual_seed(static_cast<uint64_t>(layout.n_entries));
  return torch::rand({static_cast<int64_t>(layout.n_entries), layout.n_features}, dtype) * 2 - 1;
}

// --- Layout and hash ------------------------------------------------------------------------

TEST(HashGrid, DefaultLayoutFollowsTcnn) {
  HashGridLayout l = HashGridConfig{}.layout(3);
  ASSERT_EQ(l.n_levels(), 16);
  EXPECT_EQ(l.out_dim(), 32);
  // s_l = 16 * 2^l - 1; resolution ceil(s_l) + 1; dense while resolution^3 <= 2^19.
  const uint32_t sizes[] = {4096, 32768, 262144};
  size_t offset = 0;
  for (int i = 0; i < 16; ++i) {
    SCOPED_TRACE(i);
    EXPECT_EQ(l.levels[i].scale, 16.f * std::exp2(float(i)) - 1.f);
    EXPECT_EQ(l.levels[i].resolution, 16u << i);
    EXPECT_EQ(l.levels[i].dense, i < 3);
    EXPECT_EQ(l.levels[i].size, i < 3 ? sizes[i] : 1u << 19);
    EXPECT_EQ(l.levels[i].offset, offset);
    offset += l.levels[i].size;
  }
  EXPECT_EQ(l.n_entries, offset);
  EXPECT_EQ(l.n_entries, 299008u + 13u * 524288u);
  // A non-integer growth: resolutions and dense sizes rounded up to a multiple of 8 (as tcnn).
  HashGridLayout m = make_hashgrid_layout(2, 2, 3, 10, 5, 1.5f, HashGridInterpolation::Linear);
  for (int i = 0; i < 3; ++i) {
    const float s = std::exp2(float(i) * std::log2(1.5f)) * 5.f - 1.f;
    EXPECT_EQ(m.levels[i].scale, s);
    EXPECT_EQ(m.levels[i].resolution, uint32_t(std::ceil(s)) + 1);
  }
  EXPECT_EQ(m.levels[0].resolution, 5u);
  EXPECT_EQ(m.levels[0].size, 32u);  // 5^2 = 25 -> 32
  EXPECT_TRUE(m.levels[0].dense);
}

TEST(HashGrid, HashMatchesHandComputedValues) {
  // pi = (1, 2654435761, 805459861, 3674653429); products mod 2^32, then XOR:
  // (1, 2, 3): 1 ^ (2 * 2654435761 mod 2^32 = 1013904226) ^ (3 * 805459861 = 2416379583)
  const uint32_t a[] = {1, 2, 3};
  EXPECT_EQ(hashgrid_hash(a, 3), 2892625372u);
  EXPECT_EQ(hashgrid_hash(a, 3), 1u ^ 1013904226u ^ 2416379583u);
  const uint32_t zero[] = {0, 0, 0};
  EXPECT_EQ(hashgrid_hash(zero, 3), 0u);
  const uint32_t b[] = {5, 7};  // 5 ^ (7 * 2654435761 mod 2^32)
  EXPECT_EQ(hashgrid_hash(b, 2), 1401181138u);
  // -1 as uint32 (what x < 0 gives): 0xFFFFFFFF ^ 0x9E3779B1 = 0x61C8864E.
  const uint32_t c[] = {0xFFFFFFFFu, 1, 0};
  EXPECT_EQ(hashgrid_hash(c, 3), 0x61C8864Eu);
  const uint32_t d[] = {3, 1, 4, 1};  // the fourth prime 3674653429
  EXPECT_EQ(hashgrid_hash(d, 4), 2235098387u);
  const uint32_t e[] = {100, 200, 300};
  EXPECT_EQ(hashgrid_hash(e, 3), 3655970992u);

  HashGridLayout l = HashGridConfig{}.layout(3);
  // Hashed level 5: the hash masked to T = 2^19, after the level's offset.
  EXPECT_EQ(hashgrid_vertex_index(l, 5, a), l.levels[5].offset + (2892625372u & 0x7FFFFu));
  EXPECT_EQ(hashgrid_vertex_index(l, 5, e), l.levels[5].offset + 110768u);
  // Dense level 1 (resolution 32): row-major, dimension 0 fastest.
  EXPECT_EQ(hashgrid_vertex_index(l, 1, a), l.levels[1].offset + 1 + 2 * 32 + 3 * 32 * 32);
  // Cells: floor clamped to int32, then uint32.
  EXPECT_EQ(hashgrid_cell(2.5f), 2u);
  EXPECT_EQ(hashgrid_cell(-0.5f), 0xFFFFFFFFu);
  EXPECT_EQ(hashgrid_cell(1e20f), 2147483520u);
  EXPECT_EQ(hashgrid_cell(-1e20f), 0x80000000u);
  EXPECT_EQ(hashgrid_cell(std::numeric_limits<float>::quiet_NaN()), 0x80000000u);
  EXPECT_EQ(hashgrid_cell(std::numeric_limits<float>::infinity()), 2147483520u);
}

TEST(HashGrid, ForwardReadsTheHashedAndDenseVertices) {
  // An independent scalar evaluation: corners from hashgrid_vertex_index, weights in float64.
  for (int dims : {2, 3, 4}) {
    HashGridLayout l = make_hashgrid_layout(dims, 2, 4, 10, 3, 2.5f, HashGridInterpolation::Linear);
    auto h = c10::make_intrusive<HashGridLayoutHolder>(l);
    torch::Tensor table = random_table(l);
    torch::Tensor x = test_points(40, dims);
    torch::Tensor y;
    {
      torch::NoGradGuard no_grad;
      y = hashgrid_encode(h, x, table);
    }
    auto xa = x.accessor<float, 2>();
    auto ta = table.accessor<float, 2>();
    for (int64_t i = 0; i < x.size(0); ++i)
      for (int lv = 0; lv < l.n_levels(); ++lv) {
        double expected[2] = {0, 0};
        for (int k = 0; k < (1 << dims); ++k) {
          uint32_t coords[kHashGridMaxDims];
          double w = 1;
          for (int d = 0; d < dims; ++d) {
            const float p = std::fma(xa[i][d], l.levels[lv].scale, 0.5f);
            const double s = double(p) - std::floor(double(p));
            const bool up = (k >> d) & 1;
            coords[d] = hashgrid_cell(p) + (up ? 1u : 0u);
            w *= up ? s : 1 - s;
          }
          const size_t row = hashgrid_vertex_index(l, lv, coords);
          ASSERT_LT(row, l.levels[lv].offset + l.levels[lv].size);
          for (int f = 0; f < 2; ++f) expected[f] += w * ta[int64_t(row)][f];
        }
        for (int f = 0; f < 2; ++f)
          EXPECT_NEAR(y[i][lv * 2 + f].item<float>(), expected[f], 1e-5)
              << "dims " << dims << " point " << i << " level " << lv;
      }
  }
}

// --- Fused against the reference -----------------------------------------------------------

TEST(HashGrid, FusedMatchesReferenceOnRandomConfigs) {
  int n_dense = 0, n_hashed = 0;
  for (const Case& c : random_cases()) {
    SCOPED_TRACE(describe(c));
    auto h = holder_for(c);
    const HashGridLayout& l = h->layout;
    for (const auto& lv : l.levels) (lv.dense ? n_dense : n_hashed)++;
    torch::Tensor x = test_points(300, c.dims);
    torch::Tensor table = random_table(l);
    torch::Tensor dy = torch::randn({x.size(0), l.out_dim()});
    Grads fused = run_fused(h, x, table, dy);
    Grads ref = run_reference(l, x, table, dy);
    expect_close(fused.y, ref.y, 0, 1e-5, "forward");
    expect_close(fused.dtable, ref.dtable, 1e-4, 1e-5, "table gradient");
    expect_close(fused.dx, ref.dx, 1e-4, 1e-5, "input gradient");
    EXPECT_TRUE(torch::isfinite(fused.dx).all().item<bool>());
    EXPECT_TRUE(torch::isfinite(fused.dtable).all().item<bool>());
    // The generic loop (any D and F) agrees with the specialized ones.
    hashgrid_force_generic_path(true);
    Grads generic = run_fused(h, x, table, dy);
    hashgrid_force_generic_path(false);
    expect_close(generic.y, fused.y, 0, 1e-6, "generic forward");
    expect_close(generic.dtable, fused.dtable, 1e-5, 1e-6, "generic table gradient");
    expect_close(generic.dx, fused.dx, 1e-5, 1e-6, "generic input gradient");
  }
  EXPECT_GT(n_dense, 5);
  EXPECT_GT(n_hashed, 5);
}

TEST(HashGrid, ReferenceIndicesStayInBounds) {
  for (const Case& c : random_cases()) {
    auto h = holder_for(c);
    torch::Tensor x = test_points(200, c.dims);
    for (int lv = 0; lv < h->layout.n_levels(); ++lv) {
      torch::Tensor rows = hashgrid_reference_corner_indices(h->layout, lv, x);
      EXPECT_GE(rows.min().item<int64_t>(), 0);
      EXPECT_LT(rows.max().item<int64_t>(), int64_t(h->layout.levels[lv].size));
    }
  }
}

// --- Fast forward against the generic loop, bit for bit -------------------------------------

/// [n, dims] float32 points for the bit-for-bit comparisons: test_points() (uniform, 0, 1,
/// 1 - ulp, outside the unit cube), then rows with NaN and infinities, then rows whose
/// coordinates lie exactly on a cell border of some level (x * s + 0.5 an integer).
std::vector<float> bitwise_test_points(const HashGridLayout& l, int64_t n) {
  torch::Tensor t = test_points(n, l.n_dims);
  std::vector<float> x(t.data_ptr<float>(), t.data_ptr<float>() + n * l.n_dims);
  const float kInf = std::numeric_limits<float>::infinity();
  const float bad[] = {std::nanf(""), kInf, -kInf, -std::nanf("")};
  int64_t row = n / 4;
  for (float v : bad)
    for (int d = 0; d < l.n_dims && row < n; ++d, ++row) x[size_t(row * l.n_dims + d)] = v;
  Pcg32 rng(11, 5);
  for (row = n / 2; row < n; row += 3)
    for (int d = 0; d < l.n_dims; ++d) {
      if (rng.next_u32() % 3 == 0) continue;
      const HashGridLevel& lv = l.levels[rng.next_u32() % uint32_t(l.n_levels())];
      const double k = double(rng.next_u32() % (lv.resolution + 1));
      float v = static_cast<float>((k - 0.5) / lv.scale);
      // The float nearest to the border may miss it by an ulp or two: step onto it if we can.
      for (int step = 0; step < 8; ++step) {
        const float p = std::fma(v, lv.scale, 0.5f);
        if (p == std::floor(p)) break;
        v = std::nextafter(v, p < float(k) ? kInf : -kInf);
      }
      x[size_t(row * l.n_dims + d)] = v;
    }
  return x;
}

/// Counts the elements whose bits differ (two NaNs count as equal whatever their payloads).
int64_t count_bit_differences(const std::vector<float>& a, const std::vector<float>& b,
                              int64_t* first) {
  int64_t n_diff = 0;
  for (size_t i = 0; i < a.size(); ++i) {
    if (std::isnan(a[i]) && std::isnan(b[i])) continue;
    if (std::memcmp(&a[i], &b[i], sizeof(float)) != 0 && n_diff++ == 0) *first = int64_t(i);
  }
  return n_diff;
}

TEST(HashGrid, FastForwardIsBitIdenticalToTheGenericLoop) {
  // Every (D, F) with a fast path, both interpolations; small tables so that both dense and
  // hashed levels occur; an odd n (not a multiple of any vector width) over several parallel
  // chunks, so that blocks of 16 points end with 3 or 13 of them (both halves of the F = 2
  // gathers); 7 levels and 16 (the F = 2 output transpose takes 8 levels at a time); for
  // F = 1, 2 in 3D also tables past the L2 (their levels prefetch and load point by point
  // instead of gathering); 1 and 2 threads. The fast forward is the AVX-512 kernel on CPUs that
  // have it (and then the portable specialized loops are checked too), else the portable loops.
  const bool simd = hashgrid_simd_forward_active(3, 2);
  if (!simd) std::printf("note: no AVX-512 forward on this CPU; checking the portable loops\n");
  const int saved = num_threads();
  for (int dims : {2, 3})
    for (int features : {1, 2, 4, 8})
      for (auto interp : {HashGridInterpolation::Linear, HashGridInterpolation::Smoothstep})
        for (int variant : {0, 1, 2}) {
          const bool large = variant == 2;
          if (large && (dims != 3 || features > 2)) continue;
          const int levels = variant == 1 ? 16 : 7;
          ASSERT_TRUE(hashgrid_has_fast_path(dims, features));
          Case c{dims,   features,
                 levels, large ? 18 : dims == 2 ? 10 : 12,
                 3,      levels == 7 ? 1.9f : 1.3f,
                 interp};
          SCOPED_TRACE(describe(c));
          HashGridLayout l =
              make_hashgrid_layout(c.dims, c.features, c.levels, c.log2_t, c.base, c.b, c.interp);
          int n_dense = 0;
          for (const auto& lv : l.levels) n_dense += lv.dense ? 1 : 0;
          ASSERT_GE(n_dense, 2);
          ASSERT_LE(n_dense, l.n_levels() - 2);
          const int64_t n = levels == 7 ? 4099 : 4109;
          const std::vector<float> x = bitwise_test_points(l, n);
          torch::Tensor t = random_table(l);
          const float* table = t.data_ptr<float>();
          const size_t out_size = size_t(n * l.out_dim());
          auto forward = [&](int threads, bool generic, bool portable) {
            set_num_threads(threads);
            hashgrid_force_generic_path(generic);
            hashgrid_force_portable_path(portable);
            std::vector<float> y(out_size, -7.f);
            hashgrid_forward(l, x.data(), n, table, y.data());
            hashgrid_force_generic_path(false);
            hashgrid_force_portable_path(false);
            return y;
          };
          const std::vector<float> generic = forward(1, true, false);
          struct Run {
            const char* what;
            std::vector<float> y;
          };
          std::vector<Run> runs = {{"fast, 1 thread", forward(1, false, false)},
                                   {"fast, 2 threads", forward(2, false, false)}};
          if (simd) runs.push_back({"portable, 1 thread", forward(1, false, true)});
          for (const Run& r : runs) {
            int64_t first = -1;
            const int64_t n_diff = count_bit_differences(r.y, generic, &first);
            EXPECT_EQ(n_diff, 0) << r.what << ": first at point " << first / l.out_dim()
                                 << ", feature " << first % l.out_dim() << ": "
                                 << r.y[size_t(std::max<int64_t>(first, 0))] << " vs "
                                 << generic[size_t(std::max<int64_t>(first, 0))];
          }
          // The NaN rows really are NaN, the others finite (so the NaN rule above hides nothing).
          int64_t n_nan_rows = 0;
          for (int64_t i = 0; i < n; ++i) {
            bool row_nan = false;
            for (int d = 0; d < dims; ++d)
              row_nan = row_nan || !std::isfinite(x[size_t(i * dims + d)]);
            for (int j = 0; j < l.out_dim(); ++j)
              ASSERT_EQ(std::isnan(generic[size_t(i * l.out_dim() + j)]), row_nan) << "point " << i;
            n_nan_rows += row_nan;
          }
          EXPECT_GE(n_nan_rows, 4);
        }
  set_num_threads(saved);
}

// --- Float64: finite differences ------------------------------------------------------------

/// Points whose positions on every level stay at least `margin` away from a cell face (finite
/// differences across a face see the kink of linear interpolation).
torch::Tensor interior_points(const HashGridLayout& l, int n, double margin) {
  Pcg32 rng(3, 9);
  torch::Tensor x = torch::empty({n, l.n_dims}, torch::kFloat64);
  auto a = x.accessor<double, 2>();
  for (int i = 0; i < n; ++i)
    for (int d = 0; d < l.n_dims; ++d) {
      while (true) {
        const double v = rng.next_double();
        bool ok = true;
        for (const auto& lv : l.levels) {
          const double p = v * lv.scale + 0.5, s = p - std::floor(p);
          ok = ok && s > margin && s < 1 - margin;
        }
        if (ok) {
          a[i][d] = v;
          break;
        }
      }
    }
  return x;
}

TEST(HashGrid, InputGradientsMatchFiniteDifferencesInFloat64) {
  for (auto interp : {HashGridInterpolation::Linear, HashGridInterpolation::Smoothstep})
    for (int dims : {2, 3, 4}) {
      SCOPED_TRACE(format("dims {} {}", dims,
                          interp == HashGridInterpolation::Linear ? "linear" : "smooth"));
      auto h = c10::make_intrusive<HashGridLayoutHolder>(
          make_hashgrid_layout(dims, 2, 4, 9, 4, 1.7f, interp));
      const HashGridLayout& l = h->layout;
      torch::Tensor table = random_table(l, torch::kFloat64);
      torch::Tensor x = interior_points(l, 6, 0.01);
      torch::Tensor w = torch::randn({x.size(0), l.out_dim()}, torch::kFloat64);
      auto fused = [&](const torch::Tensor& xi) { return hashgrid_encode(h, xi, table); };
      auto reference = [&](const torch::Tensor& xi) {
        return hashgrid_reference_forward(l, xi, table);
      };
      torch::Tensor numeric = testing::numeric_gradient(fused, x, w, 1e-7);
      torch::Tensor numeric_ref = testing::numeric_gradient(reference, x, w, 1e-7);
      torch::Tensor analytic = testing::autograd_gradient(fused, x, w);
      torch::Tensor analytic_ref = testing::autograd_gradient(reference, x, w);
      testing::expect_gradients_match(analytic, numeric, 1e-6, 1e-6, "fused float64 vs FD");
      testing::expect_gradients_match(analytic_ref, numeric_ref, 1e-6, 1e-6,
                                      "reference float64 vs FD");
      testing::expect_gradients_match(analytic, analytic_ref, 1e-10, 1e-10, "fused vs reference");
      // The table gradient is linear in dL/dy: exact up to rounding.
      Grads a = run_fused(h, x, table, w), b = run_reference(l, x, table, w);
      expect_close(a.dtable, b.dtable, 1e-12, 1e-12, "float64 table gradient");
      expect_close(a.y, b.y, 0, 1e-12, "float64 forward");
    }
}

// --- Out-of-range inputs --------------------------------------------------------------------

TEST(HashGrid, OutOfRangeInputsNeverLeaveTheTable) {
  // The kernels' table and gradient live between guard regions: NaN guards would poison any
  // out-of-bounds read, and a write would change the guards' sentinel.
  const float kInf = std::numeric_limits<float>::infinity();
  for (const Case& c : random_cases()) {
    SCOPED_TRACE(describe(c));
    HashGridLayout l =
        make_hashgrid_layout(c.dims, c.features, c.levels, c.log2_t, c.base, c.b, c.interp);
    const int64_t guard = 4096, n_values = int64_t(l.n_entries) * c.features;
    std::vector<float> table(size_t(n_values + 2 * guard), std::nanf(""));
    std::vector<float> grad(table.size(), 12345.f);
    torch::Tensor t = random_table(l);
    std::copy(t.data_ptr<float>(), t.data_ptr<float>() + n_values, table.begin() + guard);
    std::vector<float> specials = {
        -0.5f,   1.5f, 1e6f, -1e6f, 1e30f, -1e30f, 0.f, 1.f, std::nextafter(1.f, 0.f),
        -1e-30f, 3e9f, -3e9f};
    const int64_t n = int64_t(specials.size()) * c.dims;
    std::vector<float> x(size_t(n * c.dims), 0.5f);
    for (int64_t i = 0; i < n; ++i)
      for (int d = 0; d < c.dims; ++d)
        x[size_t(i * c.dims + d)] = specials[size_t((i + d * (i % 3)) % int64_t(specials.size()))];
    std::vector<float> y(size_t(n * l.out_dim())), dy(y.size(), 1.f), dx(x.size());
    hashgrid_forward(l, x.data(), n, table.data() + guard, y.data());
    for (float v : y) ASSERT_TRUE(std::isfinite(v));
    hashgrid_backward(l, x.data(), n, table.data() + guard, dy.data(), grad.data() + guard,
                      dx.data());
    for (float v : dx) ASSERT_TRUE(std::isfinite(v));
    for (int64_t i = 0; i < guard; ++i) {
      ASSERT_EQ(grad[size_t(i)], 12345.f);
      ASSERT_EQ(grad[size_t(n_values + guard + i)], 12345.f);
    }
    for (int64_t i = 0; i < n_values; ++i) ASSERT_TRUE(std::isfinite(grad[size_t(guard + i)]));
    // NaN and infinite inputs: NaN features for that point only, no crash, still in bounds.
    std::vector<float> bad = {std::nanf(""), kInf, -kInf};
    std::vector<float> xb(size_t(3 * c.dims), 0.25f);
    for (int i = 0; i < 3; ++i) xb[size_t(i * c.dims)] = bad[size_t(i)];
    std::vector<float> yb(size_t(3 * l.out_dim())), dxb(xb.size());
    std::vector<float> dyb(yb.size(), 1.f);
    hashgrid_forward(l, xb.data(), 3, table.data() + guard, yb.data());
    for (float v : yb) EXPECT_TRUE(std::isnan(v));
    hashgrid_backward(l, xb.data(), 3, table.data() + guard, dyb.data(), grad.data() + guard,
                      dxb.data());
    for (int64_t i = 0; i < guard; ++i) {
      ASSERT_EQ(grad[size_t(i)], 12345.f);
      ASSERT_EQ(grad[size_t(n_values + guard + i)], 12345.f);
    }
  }
}

TEST(HashGrid, NanInputGivesNanOnlyForItsPoint) {
  HashGridEncoding enc(HashGridConfig{}, 3);
  torch::Tensor x = torch::tensor({0.1f, 0.2f, 0.3f, std::nanf(""), 0.5f, 0.5f}).view({2, 3});
  torch::Tensor y = enc.forward(x);
  EXPECT_TRUE(torch::isfinite(y[0]).all().item<bool>());
  EXPECT_TRUE(torch::isnan(y[1]).all().item<bool>());
}

// --- Determinism and threads ----------------------------------------------------------------

TEST(HashGrid, TheSameBitsForAnyThreadCount) {
  Case c{3, 2, 16, 14, 16, 1.5f, HashGridInterpolation::Linear};
  auto h = holder_for(c);
  torch::Tensor x = test_points(5000, 3);
  torch::Tensor table = random_table(h->layout);
  torch::Tensor dy = torch::randn({x.size(0), h->layout.out_dim()});
  const int saved = num_threads();
  set_num_threads(1);
  Grads a = run_fused(h, x, table, dy), b = run_fused(h, x, table, dy);
  EXPECT_TRUE(torch::equal(a.y, b.y));
  EXPECT_TRUE(torch::equal(a.dx, b.dx));
  EXPECT_TRUE(torch::equal(a.dtable, b.dtable));
  // Nothing depends on the thread count or on which thread takes which task (tasks are handed
  // out dynamically, so repeated runs on 2 threads assign them differently).
  set_num_threads(2);
  for (int run = 0; run < 20; ++run) {
    SCOPED_TRACE(run);
    Grads t = run_fused(h, x, table, dy);
    EXPECT_TRUE(torch::equal(a.y, t.y));
    EXPECT_TRUE(torch::equal(a.dtable, t.dtable));
    EXPECT_TRUE(torch::equal(a.dx, t.dx));
  }
  set_num_threads(saved);
}

TEST(HashGrid, GradientsOnlyWhereRequired) {
  HashGridEncoding enc(HashGridConfig{}, 2);
  torch::Tensor x = torch::rand({64, 2});
  enc.forward(x).sum().backward();
  EXPECT_TRUE(enc.table().grad().defined());
  EXPECT_FALSE(x.grad().defined());
  EXPECT_EQ(enc.forward(torch::rand({0, 2})).sizes(), (std::vector<int64_t>{0, 32}));
}

TEST(HashGrid, SecondDerivativesAreAnError) {
  HashGridEncoding enc(HashGridConfig{}, 3);
  torch::Tensor x = torch::rand({8, 3}).requires_grad_(true);
  torch::Tensor y = enc.forward(x).pow(2).sum();
  try {
    torch::autograd::grad({y}, {x}, {}, /*retain_graph=*/true, /*create_graph=*/true);
    ADD_FAILURE() << "expected an error";
  } catch (const std::exception& e) {
    EXPECT_NE(std::string(e.what()).find("second derivatives"), std::string::npos) << e.what();
  }
}

// --- Module, registry and config ------------------------------------------------------------

TEST(HashGrid, RegistryBuildsTheModule) {
  Config cfg = yaml(
      "type: hashgrid\nn_levels: 8\nn_features_per_level: 4\nlog2_hashmap_size: 12\n"
      "finest_resolution: 256\ninterpolation: smoothstep\nseed: 3\n");
  EncodingPtr enc = create_encoding(cfg, 2);
  cfg.check_unused();
  EXPECT_EQ(enc->in_dims(), 2);
  EXPECT_EQ(enc->out_dim(), 32);
  ASSERT_EQ(enc->grid_parameters().size(), 1u);
  EXPECT_EQ(enc->parameters().size(), 1u);
  auto* grid = dynamic_cast<HashGridEncoding*>(enc.get());
  ASSERT_NE(grid, nullptr);
  EXPECT_NEAR(grid->config().per_level_scale, std::exp(std::log(16.0) / 7), 1e-6);
  EXPECT_EQ(grid->layout().levels.back().resolution, 256u);
  EXPECT_EQ(enc->to_string(),
            "hashgrid(D=2, L=8, F=4, T=2^12, N_min=16, b=1.48599, N_max=256, smoothstep, 4 dense "
            "+ 4 hashed levels, 85312 params)");
  // Deterministic initialisation within [-init_scale, init_scale].
  HashGridConfig hc;
  hc.log2_hashmap_size = 10;
  HashGridEncoding a(hc, 3), b(hc, 3);
  EXPECT_TRUE(torch::equal(a.table(), b.table()));
  EXPECT_LE(a.table().abs().max().item<float>(), 1e-4f);
  EXPECT_GT(a.table().abs().max().item<float>(), 0.9e-4f);
  hc.seed = 1;
  EXPECT_FALSE(torch::equal(HashGridEncoding(hc, 3).table(), a.table()));
}

TEST(HashGrid, ToStringOfDefaults) {
  HashGridEncoding enc(HashGridConfig{}, 3);
  EXPECT_EQ(enc.to_string(),
            "hashgrid(D=3, L=16, F=2, T=2^19, N_min=16, b=2, N_max=524288, linear, 3 dense + 13 "
            "hashed levels, 14229504 params)");
  EXPECT_NE(enc.input_domain().find("[0, 1]"), std::string::npos);
}

TEST(HashGrid, ConfigErrors) {
  auto build = [](const std::string& text, int dims = 3) {
    return create_encoding(yaml("type: hashgrid\n" + text), dims);
  };
  NR_EXPECT_THROW_MSG(build("n_levels: 0\n"), ConfigError, "n_levels must be in [1, 32]");
  NR_EXPECT_THROW_MSG(build("n_levels: 33\n"), ConfigError, "n_levels");
  NR_EXPECT_THROW_MSG(build("per_level_scale: 1.5\nfinest_resolution: 512\n"), ConfigError,
                      "not both");
  NR_EXPECT_THROW_MSG(build("n_features_per_level: 3\n"), ConfigError, "1, 2, 4 or 8");
  NR_EXPECT_THROW_MSG(build("log2_hashmap_size: 40\n"), ConfigError, "log2_hashmap_size");
  NR_EXPECT_THROW_MSG(build("base_resolution: 1\n"), ConfigError, "base_resolution");
  NR_EXPECT_THROW_MSG(build("per_level_scale: 0.5\n"), ConfigError, ">= 1");
  NR_EXPECT_THROW_MSG(build("finest_resolution: 8\n"), ConfigError, ">= base_resolution");
  NR_EXPECT_THROW_MSG(build("n_levels: 32\nper_level_scale: 2\n"), ConfigError, "2^24");
  NR_EXPECT_THROW_MSG(build("interpolation: cubic\n"), ConfigError, "interpolation");
  NR_EXPECT_THROW_MSG(build("init_scale: -1\n"), ConfigError, "init_scale");
  NR_EXPECT_THROW_MSG(build("", 8), ConfigError, "at most 7");
  // The error points at the offending line.
  try {
    build("n_levels: 16\nper_level_scale: 1.5\nfinest_resolution: 512\n");
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.where().line, 4);
    EXPECT_NE(std::string(e.what()).find("<test>:4"), std::string::npos) << e.what();
  }
  // Strict keys: a typo is reported by check_unused().
  Config typo = yaml("type: hashgrid\nn_level: 4\n");
  create_encoding(typo, 3);
  NR_EXPECT_THROW_MSG(typo.check_unused(), ConfigError, "n_level");
}

TEST(HashGrid, EveryKeyIsDocumented) {
  // configs/README.md's "Encodings (schema `encoding`)" table lists every key hashgrid reads.
  std::ifstream in(testing::source_dir() / "configs/README.md");
  ASSERT_TRUE(in);
  std::set<std::string> documented;
  bool inside = false;
  std::string line;
  const std::regex row(R"(^\|\s*`([^`]+)`)");
  std::smatch m;
  while (std::getline(in, line)) {
    if (line.rfind("## ", 0) == 0) inside = line.find("(schema `encoding`)") != std::string::npos;
    if (inside && std::regex_search(line, m, row)) documented.insert(m[1]);
  }
  create_encoding(yaml("type: hashgrid\nfinest_resolution: 64\n"), 3);
  create_encoding(yaml("type: hashgrid\n"), 3);
  int n = 0;
  for (const auto& [key, info] : config_keys_read()) {
    if (key.rfind("encoding:", 0) != 0) continue;
    ++n;
    EXPECT_TRUE(documented.count(key.substr(9))) << key << " is not in configs/README.md";
  }
  EXPECT_GE(n, 10);
}

}  // namespace
}  // namespace nrlab::neural
