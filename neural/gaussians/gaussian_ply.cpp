// The 3DGS .ply layout on top of datasets/formats/ply.h: which properties, in which order, and
// how the channel-major f_rest block maps to the cloud's [N,16,3] SH array.
#include "neural/gaussians/gaussian_ply.h"

#include <algorithm>
#include <charconv>
#include <cmath>

#include "core/base/check.h"
#include "core/base/error.h"
#include "core/base/format.h"
#include "datasets/formats/ply.h"

namespace nrlab::neural {

namespace fs = std::filesystem;

namespace {

constexpr int kMaxDegree = 3;
constexpr const char* kDegreeComment = "nrlab sh_degree ";
// Where each group starts among the 62 properties of the layout (gaussian_ply_property_names).
constexpr size_t kNormalsAt = 3, kDcAt = 6, kRestAt = 9, kOpacityAt = 54, kScaleAt = 55,
                 kRotAt = 58;

/// The properties every file must have (f_rest_i aside), in the layout's order.
const std::vector<std::string>& required_names() {
  static const std::vector<std::string> names = {
      "x",       "y",       "z",       "f_dc_0", "f_dc_1", "f_dc_2", "opacity",
      "scale_0", "scale_1", "scale_2", "rot_0",  "rot_1",  "rot_2",  "rot_3"};
  return names;
}

/// Sorted indices as ranges: "0..8, 10, 12..13".
std::string ranges(const std::vector<int>& sorted) {
  std::string s;
  for (size_t i = 0; i < sorted.size();) {
    size_t j = i;
    while (j + 1 < sorted.size() && sorted[j + 1] == sorted[j] + 1) ++j;
    s += (s.empty() ? "" : ", ") +
         (j == i ? std::to_string(sorted[i]) : format("{}..{}", sorted[i], sorted[j]));
    i = j + 1;
  }
  return s;
}

/// The degree of a count of f_rest properties (3 ((d + 1)^2 - 1)), or -1.
int degree_of_rest_count(size_t n) {
  for (int d = 0; d <= kMaxDegree; ++d)
    if (n == static_cast<size_t>(3 * (sh_count(d) - 1))) return d;
  return -1;
}

/// The f_rest columns ordered by index (f_rest_0 first), checked to be numbered 0..n-1.
std::vector<const std::vector<float>*> rest_columns(const datasets::PlyVertices& v, int& degree) {
  std::vector<std::pair<int, size_t>> found;  // (i of f_rest_i, column)
  for (size_t c = 0; c < v.names.size(); ++c) {
    const std::string& name = v.names[c];
    if (name.rfind("f_rest_", 0) != 0) continue;
    const char* begin = name.data() + 7;
    const char* end = name.data() + name.size();
    int i = -1;
    const auto r = std::from_chars(begin, end, i);
    if (begin == end || r.ec != std::errc() || r.ptr != end || i < 0)
      throw InputError(v.file, format("vertex property '{}' is not f_rest_<index>", name));
    found.emplace_back(i, c);
  }
  std::sort(found.begin(), found.end());
  std::vector<int> indices;
  for (const auto& f : found) indices.push_back(f.first);

  degree = degree_of_rest_count(found.size());
  if (degree < 0)
    throw InputError(v.file,
                     format("{} f_rest properties (f_rest_{}): a 3D Gaussian splatting file has 0, "
                            "9, 24 or 45 (SH degree 0 to 3)",
                            found.size(), ranges(indices)));
  for (size_t i = 0; i < found.size(); ++i)
    if (found[i].first != static_cast<int>(i))
      throw InputError(v.file, format("the f_rest properties are f_rest_{}, not f_rest_0..{}",
                                      ranges(indices), found.size() - 1));
  std::vector<const std::vector<float>*> out;
  for (const auto& f : found) out.push_back(&v.columns[f.second]);
  return out;
}

/// InputError naming the lowest vertex (and its property) holding NaN or Inf.
void check_finite(const datasets::PlyVertices& v, const std::vector<std::string>& names) {
  int64_t worst = v.count;
  std::string name;
  float value = 0;
  for (const std::string& n : names) {
    const std::vector<float>& c = v.column(n);
    const auto it = std::find_if(c.begin(), c.begin() + std::min<int64_t>(worst, v.count),
                                 [](float x) { return !std::isfinite(x); });
    if (it != c.begin() + std::min<int64_t>(worst, v.count)) {
      worst = it - c.begin();
      name = n;
      value = *it;
    }
  }
  if (worst < v.count)
    throw InputError(
        v.file, format("vertex {}: property '{}' is {} (a Gaussian's values must be finite)", worst,
                       name, value));
}

/// The degree a `nrlab sh_degree D` comment states, or -1 without one.
int commented_degree(const datasets::PlyVertices& v, int file_degree) {
  int degree = -1;
  for (const std::string& c : v.comments) {
    if (c.rfind(kDegreeComment, 0) != 0) continue;
    const std::string_view d = std::string_view(c).substr(std::string_view(kDegreeComment).size());
    int value = -1;
    const auto r = std::from_chars(d.data(), d.data() + d.size(), value);
    if (d.empty() || r.ec != std::errc() || r.ptr != d.data() + d.size() || value < 0 ||
        value > file_degree)
      throw InputError(v.file,
                       format("comment '{}': the SH degree must be 0..{} (the file's f_rest "
                              "properties hold degree {})",
                              c, file_degree, file_degree));
    degree = value;
  }
  return degree;
}

/// A strided copy: to[i * to_stride + to_offset] = from[i * from_stride + from_offset].
struct StridedCopy {
  const float* from;
  size_t from_stride, from_offset;
  float* to;
  size_t to_stride, to_offset;
};

/// Runs every copy for i in [0, n), in blocks of Gaussians that stay in cache: one copy at a
/// time over the whole cloud would stream the [N,16,3] SH array from memory once per
/// coefficient (48 times).
void copy_blocked(const std::vector<StridedCopy>& copies, size_t n) {
  constexpr size_t kBlock = 2048;
  for (size_t b = 0; b < n; b += kBlock) {
    const size_t e = std::min(n, b + kBlock);
    for (const StridedCopy& c : copies)
      for (size_t i = b; i < e; ++i)
        c.to[i * c.to_stride + c.to_offset] = c.from[i * c.from_stride + c.from_offset];
  }
}

}  // namespace

void GaussianCloud::resize(int64_t n) {
  NR_CHECK(n, >=, 0);
  const size_t u = static_cast<size_t>(n);
  count = n;
  positions.assign(3 * u, 0.0f);
  sh.assign(static_cast<size_t>(kGaussianShCoefficients) * 3 * u, 0.0f);
  opacity_logits.assign(u, 0.0f);
  log_scales.assign(3 * u, 0.0f);
  rotations.assign(4 * u, 0.0f);
}

std::string GaussianCloud::to_string() const {
  return format("{} Gaussians, SH degree {}", count, sh_degree);
}

std::vector<std::string> gaussian_ply_property_names() {
  std::vector<std::string> names = {"x", "y", "z", "nx", "ny", "nz", "f_dc_0", "f_dc_1", "f_dc_2"};
  for (int i = 0; i < 3 * (kGaussianShCoefficients - 1); ++i)
    names.push_back(format("f_rest_{}", i));
  for (const char* n :
       {"opacity", "scale_0", "scale_1", "scale_2", "rot_0", "rot_1", "rot_2", "rot_3"})
    names.emplace_back(n);
  return names;
}

GaussianCloud read_gaussian_ply(const fs::path& path) {
  const datasets::PlyVertices v = datasets::read_ply(path);

  // Every required property, the missing ones listed together.
  std::string missing;
  for (const std::string& n : required_names())
    if (!v.has(n)) missing += (missing.empty() ? "" : ", ") + n;
  if (!missing.empty()) {
    std::string has;
    for (const std::string& n : v.names) has += (has.empty() ? "" : " ") + n;
    throw InputError(v.file,
                     format("not a 3D Gaussian splatting file: no vertex property {} (it has: {})",
                            missing, has.empty() ? "none" : has));
  }

  // The SH block: its degree from the f_rest count, maybe lowered by nrlab's comment.
  int file_degree = 0;
  const std::vector<const std::vector<float>*> rest = rest_columns(v, file_degree);
  std::vector<std::string> used = required_names();
  for (size_t i = 0; i < rest.size(); ++i) used.push_back(format("f_rest_{}", i));
  check_finite(v, used);
  const int per_channel = sh_count(file_degree) - 1;  // f_rest values per colour channel
  const int stated = commented_degree(v, file_degree);
  const int degree = stated >= 0 ? stated : file_degree;
  for (int c = 0; c < 3; ++c)
    for (int k = sh_count(degree); k < sh_count(file_degree); ++k) {
      const size_t i = static_cast<size_t>(c * per_channel + k - 1);
      const std::vector<float>& col = *rest[i];
      const auto it = std::find_if(col.begin(), col.end(), [](float x) { return x != 0; });
      if (it != col.end())
        throw InputError(
            v.file,
            format("the comment '{}{}' states SH degree {}, but vertex {} has f_rest_{} = {}",
                   kDegreeComment, degree, degree, it - col.begin(), i, *it));
    }

  // The arrays.
  GaussianCloud g;
  g.resize(v.count);
  g.sh_degree = degree;
  const size_t n = static_cast<size_t>(v.count);
  constexpr size_t kSh = kGaussianShCoefficients;
  std::vector<StridedCopy> copies;
  auto scatter = [&copies](const std::vector<float>& from, std::vector<float>& to, size_t stride,
                           size_t offset) {
    copies.push_back({from.data(), 1, 0, to.data(), stride, offset});
  };
  const char* xyz[] = {"x", "y", "z"};
  for (size_t j = 0; j < 3; ++j) {
    scatter(v.column(xyz[j]), g.positions, 3, j);
    scatter(v.column(format("scale_{}", j)), g.log_scales, 3, j);
    scatter(v.column(format("f_dc_{}", j)), g.sh, 3 * kSh, j);
  }
  for (size_t j = 0; j < 4; ++j) scatter(v.column(format("rot_{}", j)), g.rotations, 4, j);
  scatter(v.column("opacity"), g.opacity_logits, 1, 0);
  // f_rest is channel-major (f_rest_{c (K-1) + k-1}); the cloud is [n][k][c].
  for (size_t c = 0; c < 3; ++c)
    for (size_t k = 1; k < static_cast<size_t>(sh_count(degree)); ++k)
      scatter(*rest[c * static_cast<size_t>(per_channel) + k - 1], g.sh, 3 * kSh, k * 3 + c);
  copy_blocked(copies, n);
  return g;
}

void write_gaussian_ply(const fs::path& path, const GaussianCloud& cloud) {
  NR_CHECK(cloud.count, >=, 0);
  NR_CHECK(cloud.sh_degree, >=, 0);
  NR_CHECK(cloud.sh_degree, <=, kMaxDegree);
  const size_t n = static_cast<size_t>(cloud.count);
  NR_CHECK(cloud.positions.size(), ==, 3 * n);
  NR_CHECK(cloud.sh.size(), ==, static_cast<size_t>(kGaussianShCoefficients) * 3 * n);
  NR_CHECK(cloud.opacity_logits.size(), ==, n);
  NR_CHECK(cloud.log_scales.size(), ==, 3 * n);
  NR_CHECK(cloud.rotations.size(), ==, 4 * n);

  // One column per property of the layout, in its order (zeros by default: normals, and SH
  // coefficients above the cloud's degree).
  const std::vector<std::string> names = gaussian_ply_property_names();
  NR_CHECK(names[kNormalsAt], ==, std::string("nx"));
  NR_CHECK(names[kOpacityAt], ==, std::string("opacity"));
  NR_CHECK(names[kRotAt], ==, std::string("rot_0"));
  std::vector<std::vector<float>> columns(names.size(), std::vector<float>(n, 0.0f));
  std::vector<StridedCopy> copies;
  auto gather = [&copies](const std::vector<float>& from, size_t stride, size_t offset,
                          std::vector<float>& to) {
    copies.push_back({from.data(), stride, offset, to.data(), 1, 0});
  };
  constexpr size_t kSh = kGaussianShCoefficients;
  for (size_t j = 0; j < 3; ++j) {
    gather(cloud.positions, 3, j, columns[j]);
    gather(cloud.sh, 3 * kSh, j, columns[kDcAt + j]);
    gather(cloud.log_scales, 3, j, columns[kScaleAt + j]);
  }
  for (size_t c = 0; c < 3; ++c)
    for (size_t k = 1; k < static_cast<size_t>(sh_count(cloud.sh_degree)); ++k)
      gather(cloud.sh, 3 * kSh, k * 3 + c, columns[kRestAt + c * (kSh - 1) + (k - 1)]);
  gather(cloud.opacity_logits, 1, 0, columns[kOpacityAt]);
  for (size_t j = 0; j < 4; ++j) gather(cloud.rotations, 4, j, columns[kRotAt + j]);
  copy_blocked(copies, n);

  datasets::write_ply(path, names, columns,
                      {"written by nrlab: 3D Gaussian splatting (graphdeco-inria layout, values "
                       "before activation)",
                       format("{}{}", kDegreeComment, cloud.sh_degree)});
}

}  // namespace nrlab::neural
