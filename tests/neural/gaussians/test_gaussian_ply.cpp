// nrlab-test-labels: unit
// The 3DGS .ply layout: clouds written and read back bit for bit (degrees 3 and 1); the written
// header and bytes checked against the layout spelled out here (62 floats in the original's
// order, f_rest channel-major); the two checked-in fixtures (one in the original's exact binary
// layout, one ascii exporter-style) read to their known values; and the errors.
#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
#include <limits>
#include <numbers>
#include <numeric>
#include <random>
#include <sstream>

#include "core/base/error.h"
#include "core/base/format.h"
#include "core/base/fs.h"
#include "datasets/formats/ply.h"
#include "neural/gaussians/gaussian_ply.h"
#include "tests/testing/testing.h"

namespace nrlab::neural {
namespace {

namespace fs = std::filesystem;

fs::path fixture(const char* name) {
  return testing::source_dir() / "datasets/fixtures/gaussians_ply" / name;
}

/// Index of SH coefficient k of channel c of Gaussian n in GaussianCloud::sh.
size_t sh_at(size_t n, size_t k, size_t c) {
  return (n * 16 + k) * 3 + c;
}

/// A cloud of random values, zero SH above `degree`.
GaussianCloud random_cloud(int64_t n, int degree, uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(-3, 3);
  GaussianCloud g;
  g.resize(n);
  g.sh_degree = degree;
  for (auto* v : {&g.positions, &g.opacity_logits, &g.log_scales, &g.rotations})
    for (float& x : *v) x = u(rng);
  for (size_t i = 0; i < static_cast<size_t>(n); ++i)
    for (size_t k = 0; k < static_cast<size_t>((degree + 1) * (degree + 1)); ++k)
      for (size_t c = 0; c < 3; ++c) g.sh[sh_at(i, k, c)] = u(rng);
  return g;
}

void expect_bits(const std::vector<float>& a, const std::vector<float>& b, const char* what) {
  ASSERT_EQ(a.size(), b.size()) << what;
  for (size_t i = 0; i < a.size(); ++i)
    EXPECT_EQ(std::bit_cast<uint32_t>(a[i]), std::bit_cast<uint32_t>(b[i]))
        << what << "[" << i << "]";
}

void expect_same(const GaussianCloud& a, const GaussianCloud& b) {
  EXPECT_EQ(a.count, b.count);
  EXPECT_EQ(a.sh_degree, b.sh_degree);
  expect_bits(a.positions, b.positions, "positions");
  expect_bits(a.sh, b.sh, "sh");
  expect_bits(a.opacity_logits, b.opacity_logits, "opacity_logits");
  expect_bits(a.log_scales, b.log_scales, "log_scales");
  expect_bits(a.rotations, b.rotations, "rotations");
}

/// The layout as the original's construct_list_of_attributes spells it, written out here.
std::vector<std::string> original_names() {
  std::vector<std::string> n = {"x", "y", "z", "nx", "ny", "nz", "f_dc_0", "f_dc_1", "f_dc_2"};
  for (int i = 0; i < 45; ++i) n.push_back("f_rest_" + std::to_string(i));
  for (const char* s :
       {"opacity", "scale_0", "scale_1", "scale_2", "rot_0", "rot_1", "rot_2", "rot_3"})
    n.push_back(s);
  return n;
}

TEST(GaussianPly, RoundTripDegree3IsBitExact) {
  testing::ScratchDir dir;
  GaussianCloud g = random_cloud(257, 3, 1);
  g.positions[5] = -0.0f;
  g.opacity_logits[3] = std::bit_cast<float>(uint32_t{1});  // a denormal survives too
  write_gaussian_ply(dir / "g.ply", g);
  expect_same(read_gaussian_ply(dir / "g.ply"), g);
  EXPECT_EQ(g.to_string(), "257 Gaussians, SH degree 3");
}

TEST(GaussianPly, RoundTripDegree1KeepsItsDegree) {
  testing::ScratchDir dir;
  const GaussianCloud g = random_cloud(40, 1, 2);
  write_gaussian_ply(dir / "g1.ply", g);
  const GaussianCloud r = read_gaussian_ply(dir / "g1.ply");
  expect_same(r, g);
  // The file still has all 45 f_rest, zero above degree 1 (coefficients 4..15).
  const datasets::PlyVertices v = datasets::read_ply(dir / "g1.ply");
  EXPECT_EQ(v.names, original_names());
  for (int c = 0; c < 3; ++c)
    for (int k = 1; k < 16; ++k) {
      const std::vector<float>& col = v.column(format("f_rest_{}", c * 15 + k - 1));
      for (size_t n = 0; n < col.size(); ++n)
        EXPECT_EQ(col[n],
                  k < 4 ? g.sh[sh_at(n, static_cast<size_t>(k), static_cast<size_t>(c))] : 0.0f);
    }
}

TEST(GaussianPly, WriterZeroesCoefficientsAboveTheDegree) {
  testing::ScratchDir dir;
  GaussianCloud g = random_cloud(3, 0, 3);
  g.sh[sh_at(1, 5, 2)] = 7;  // stale, above degree 0
  write_gaussian_ply(dir / "g0.ply", g);
  const GaussianCloud r = read_gaussian_ply(dir / "g0.ply");
  EXPECT_EQ(r.sh_degree, 0);
  EXPECT_EQ(r.sh[sh_at(1, 5, 2)], 0.0f);
  EXPECT_EQ(r.sh[sh_at(1, 0, 2)], g.sh[sh_at(1, 0, 2)]);
}

TEST(GaussianPly, WrittenFileHas62FloatsInTheOriginalOrder) {
  testing::ScratchDir dir;
  const int64_t n = 5;
  const GaussianCloud g = random_cloud(n, 3, 4);
  write_gaussian_ply(dir / "g.ply", g);
  const std::string bytes = read_file(dir / "g.ply");
  const size_t end = bytes.find("end_header\n");
  ASSERT_NE(end, std::string::npos);
  const size_t header = end + std::string("end_header\n").size();
  EXPECT_EQ(bytes.size(), header + 62 * 4 * static_cast<size_t>(n));

  // The header, line by line.
  std::istringstream in(bytes.substr(0, header));
  std::string line;
  std::vector<std::string> properties;
  bool nrlab_comment = false, vertex_line = false;
  std::getline(in, line);
  EXPECT_EQ(line, "ply");
  std::getline(in, line);
  EXPECT_EQ(line, "format binary_little_endian 1.0");
  while (std::getline(in, line)) {
    if (line.rfind("comment ", 0) == 0)
      nrlab_comment |= line.find("nrlab") != std::string::npos;
    else if (line == "element vertex 5")
      vertex_line = true;
    else if (line.rfind("property ", 0) == 0) {
      EXPECT_EQ(line.rfind("property float ", 0), 0u) << line;
      properties.push_back(line.substr(std::string("property float ").size()));
    } else
      EXPECT_EQ(line, "end_header");
  }
  EXPECT_TRUE(nrlab_comment);
  EXPECT_TRUE(vertex_line);
  EXPECT_EQ(properties, original_names());
  EXPECT_EQ(gaussian_ply_property_names(), original_names());

  // The records, float by float: normals 0, f_rest channel-major.
  auto at = [&](size_t i, size_t p) {
    float f;
    std::memcpy(&f, bytes.data() + header + (i * 62 + p) * 4, 4);
    return f;
  };
  for (size_t i = 0; i < static_cast<size_t>(n); ++i) {
    for (size_t j = 0; j < 3; ++j) {
      EXPECT_EQ(at(i, j), g.positions[i * 3 + j]);
      EXPECT_EQ(at(i, 3 + j), 0.0f);
      EXPECT_EQ(at(i, 6 + j), g.sh[sh_at(i, 0, j)]);
      EXPECT_EQ(at(i, 55 + j), g.log_scales[i * 3 + j]);
    }
    for (size_t c = 0; c < 3; ++c)
      for (size_t k = 1; k < 16; ++k) EXPECT_EQ(at(i, 9 + c * 15 + k - 1), g.sh[sh_at(i, k, c)]);
    EXPECT_EQ(at(i, 54), g.opacity_logits[i]);
    for (size_t j = 0; j < 4; ++j) EXPECT_EQ(at(i, 58 + j), g.rotations[i * 4 + j]);
  }
}

TEST(GaussianPly, OriginalLayoutFixture) {
  const GaussianCloud g = read_gaussian_ply(fixture("original_layout.ply"));
  ASSERT_EQ(g.count, 4);
  EXPECT_EQ(g.sh_degree, 3);
  for (size_t n = 0; n < 4; ++n) {
    const double d = static_cast<double>(n);
    EXPECT_EQ(g.positions[n * 3 + 0], static_cast<float>(d + 0.125));
    EXPECT_EQ(g.positions[n * 3 + 1], static_cast<float>(d + 0.25));
    EXPECT_EQ(g.positions[n * 3 + 2], static_cast<float>(-(d + 0.375)));
    for (size_t c = 0; c < 3; ++c) {
      EXPECT_EQ(g.sh[sh_at(n, 0, c)], static_cast<float>(0.5 * static_cast<double>(c) - d));
      // f_rest_i = n + i / 100, i = 15 c + k - 1 (channel-major).
      for (size_t k = 1; k < 16; ++k)
        EXPECT_EQ(g.sh[sh_at(n, k, c)],
                  static_cast<float>(d + static_cast<double>(c * 15 + k - 1) / 100))
            << "vertex " << n << " coefficient " << k << " channel " << c;
      EXPECT_EQ(g.log_scales[n * 3 + c], static_cast<float>(-(d + 1) - static_cast<double>(c) / 4));
    }
    EXPECT_EQ(g.opacity_logits[n], static_cast<float>(d - 1.5));
    for (size_t j = 0; j < 4; ++j)
      EXPECT_EQ(g.rotations[n * 4 + j], static_cast<float>(d + 1 + static_cast<double>(j) * 0.125));
  }
  // The fixture's normals (100 + n, ...) appear nowhere.
  for (const auto* v : {&g.positions, &g.sh, &g.opacity_logits, &g.log_scales, &g.rotations})
    for (float x : *v) EXPECT_LT(std::abs(x), 99.0f);
}

TEST(GaussianPly, Degree0AsciiFixture) {
  const GaussianCloud g = read_gaussian_ply(fixture("degree0_ascii.ply"));
  ASSERT_EQ(g.count, 3);
  EXPECT_EQ(g.sh_degree, 0);
  const std::vector<float> positions = {
      1.25f, -2.5f, 3.75f, 0, 0, 0, -10.5f, 20.25f, static_cast<float>(0.001)};
  EXPECT_EQ(g.positions, positions);
  EXPECT_EQ(g.opacity_logits, (std::vector<float>{2.5f, -1, 0}));
  EXPECT_EQ(g.log_scales, (std::vector<float>{-4, -4.5f, -5, -1, -2, -3, 0.5f, 0.25f, 0.125f}));
  EXPECT_EQ(g.rotations, (std::vector<float>{1, 0, 0, 0, 0.5f, 0.5f, 0.5f, 0.5f, 2, 0, -1, 0}));
  const float dc[3][3] = {{1.5f, -0.5f, 0.25f}, {0.75f, 0.125f, -2}, {3, -3, 0.5f}};
  for (size_t n = 0; n < 3; ++n)
    for (size_t c = 0; c < 3; ++c) {
      EXPECT_EQ(g.sh[sh_at(n, 0, c)], dc[n][c]);
      for (size_t k = 1; k < 16; ++k) EXPECT_EQ(g.sh[sh_at(n, k, c)], 0.0f);
    }
  // Its colours are there for the generic reader, unused here.
  EXPECT_EQ(datasets::read_ply(fixture("degree0_ascii.ply")).column("red"),
            (std::vector<float>{255, 10, 0}));
}

TEST(GaussianPly, ShDcConvention) {
  EXPECT_EQ(rgb_to_sh_dc(0.5f), 0.0f);
  EXPECT_NEAR(rgb_to_sh_dc(1.0f), std::sqrt(std::numbers::pi), 1e-6);  // 0.5 / (1 / (2 sqrt(pi)))
  EXPECT_NEAR(sh_dc_to_rgb(rgb_to_sh_dc(0.8f)), 0.8f, 1e-7);
  EXPECT_NEAR(sh_dc_to_rgb(-1.0f), 0.5 - 0.28209479177387814, 1e-7);
}

// --- Errors --------------------------------------------------------------------------------

/// Writes a PLY with `names` (values from `value(vertex, property)`) for the error tests.
fs::path write_table(const testing::ScratchDir& dir, const std::string& file,
                     const std::vector<std::string>& names, size_t n,
                     float (*value)(size_t, const std::string&),
                     std::vector<std::string> comments = {}) {
  std::vector<std::vector<float>> cols;
  for (const std::string& name : names) {
    cols.emplace_back();
    for (size_t i = 0; i < n; ++i) cols.back().push_back(value(i, name));
  }
  datasets::write_ply(dir / file, names, cols, comments);
  return dir / file;
}

float ones(size_t, const std::string&) {
  return 1;
}

void expect_error(const fs::path& file, const std::string& detail) {
  try {
    read_gaussian_ply(file);
    ADD_FAILURE() << "expected InputError containing \"" << detail << "\" for " << file;
  } catch (const InputError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find(file.string()), std::string::npos) << m;
    EXPECT_NE(m.find(detail), std::string::npos) << m;
  }
}

std::vector<std::string> without(std::vector<std::string> names,
                                 const std::vector<std::string>& drop) {
  std::erase_if(names, [&](const std::string& n) {
    return std::find(drop.begin(), drop.end(), n) != drop.end();
  });
  return names;
}

TEST(GaussianPly, MissingProperties) {
  testing::ScratchDir d;
  expect_error(
      write_table(d, "m.ply", without(original_names(), {"opacity", "rot_3"}), 2, ones),
      "not a 3D Gaussian splatting file: no vertex property opacity, rot_3 (it has: x y z nx");
  expect_error(write_table(d, "pts.ply", {"x", "y", "z"}, 2, ones),
               "no vertex property f_dc_0, f_dc_1, f_dc_2, opacity, scale_0");
}

TEST(GaussianPly, NormalsAreOptionalAndIgnored) {
  testing::ScratchDir d;
  const GaussianCloud g = read_gaussian_ply(
      write_table(d, "nonormals.ply", without(original_names(), {"nx", "ny", "nz"}), 2, ones));
  EXPECT_EQ(g.sh_degree, 3);
  auto nan_normals = [](size_t, const std::string& name) {
    return name[0] == 'n' ? std::numeric_limits<float>::quiet_NaN() : 1.0f;
  };
  const GaussianCloud h =
      read_gaussian_ply(write_table(d, "nannormals.ply", original_names(), 2, nan_normals));
  EXPECT_EQ(h.positions, std::vector<float>(6, 1.0f));
}

TEST(GaussianPly, FRestCountsAndNumbering) {
  testing::ScratchDir d;
  std::vector<std::string> base = original_names();
  std::erase_if(base, [](const std::string& n) { return n.rfind("f_rest_", 0) == 0; });
  auto with_rest = [&](std::vector<int> indices) {
    std::vector<std::string> n = base;
    for (int i : indices) n.push_back("f_rest_" + std::to_string(i));
    return n;
  };
  std::vector<int> twelve(12);
  std::iota(twelve.begin(), twelve.end(), 0);
  expect_error(
      write_table(d, "twelve.ply", with_rest(twelve), 1, ones),
      "12 f_rest properties (f_rest_0..11): a 3D Gaussian splatting file has 0, 9, 24 or 45");
  expect_error(write_table(d, "gap.ply", with_rest({0, 1, 2, 3, 4, 5, 6, 7, 9}), 1, ones),
               "the f_rest properties are f_rest_0..7, 9, not f_rest_0..8");
  std::vector<std::string> odd = with_rest({0, 1, 2, 3, 4, 5, 6, 7});
  odd.push_back("f_rest_x");
  expect_error(write_table(d, "name.ply", odd, 1, ones),
               "vertex property 'f_rest_x' is not f_rest_<index>");
  // 9 in any order: degree 1.
  const GaussianCloud g = read_gaussian_ply(write_table(
      d, "deg1.ply", with_rest({8, 0, 7, 1, 6, 2, 5, 3, 4}), 1, [](size_t, const std::string& n) {
        return n.rfind("f_rest_", 0) == 0 ? std::stof(n.substr(7)) : 0.5f;
      }));
  EXPECT_EQ(g.sh_degree, 1);
  // f_rest_{3c + k - 1} is coefficient k of channel c.
  for (size_t c = 0; c < 3; ++c)
    for (size_t k = 1; k < 4; ++k)
      EXPECT_EQ(g.sh[sh_at(0, k, c)], static_cast<float>(3 * c + k - 1));
  EXPECT_EQ(g.sh[sh_at(0, 4, 0)], 0.0f);
}

TEST(GaussianPly, NonFiniteValues) {
  testing::ScratchDir d;
  expect_error(write_table(d, "nan.ply", original_names(), 4,
                           [](size_t i, const std::string& n) {
                             return i == 2 && n == "opacity"
                                        ? std::numeric_limits<float>::quiet_NaN()
                                        : 1.0f;
                           }),
               "vertex 2: property 'opacity' is nan");
  // The lowest vertex is named, whichever property comes first.
  expect_error(write_table(d, "inf.ply", original_names(), 4,
                           [](size_t i, const std::string& n) {
                             if (i == 3 && n == "x") return std::numeric_limits<float>::infinity();
                             if (i == 1 && n == "f_rest_3")
                               return -std::numeric_limits<float>::infinity();
                             return 1.0f;
                           }),
               "vertex 1: property 'f_rest_3' is -inf");
}

TEST(GaussianPly, DegreeComment) {
  testing::ScratchDir d;
  expect_error(write_table(d, "big.ply", original_names(), 1, ones, {"nrlab sh_degree 4"}),
               "comment 'nrlab sh_degree 4': the SH degree must be 0..3");
  expect_error(write_table(d, "nonzero.ply", original_names(), 1, ones, {"nrlab sh_degree 1"}),
               "the comment 'nrlab sh_degree 1' states SH degree 1, but vertex 0 has f_rest_3 = 1");
}

}  // namespace
}  // namespace nrlab::neural
