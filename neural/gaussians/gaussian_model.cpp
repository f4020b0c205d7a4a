#include "neural/gaussians/gaussian_model.h"

#include <algorithm>
#include <cmath>
#include <unordered_map>

#include "core/base/check.h"
#include "core/base/format.h"
#include "core/base/parallel.h"
#include "neural/gaussians/gaussian_sh.h"
#include "neural/interop.h"

namespace nrlab::neural {

namespace {

constexpr int kRestCoefficients = kGaussianShCoefficients - 1;

double logit(double p) { return std::log(p / (1 - p)); }

}  // namespace

GaussianModel::GaussianModel(const InitialPoints& points, double initial_opacity) {
  NR_CHECK_SHAPE(points.positions, -1, 3);
  const int64_t n = points.positions.size(0);
  NR_CHECK_SHAPE(points.colors, n, 3);
  NR_CHECK_MSG(initial_opacity > 0 && initial_opacity < 1, "initial opacity {} not in (0, 1)",
               initial_opacity);
  torch::NoGradGuard no_grad;
  const torch::Tensor pos = points.positions.to(torch::kFloat32).contiguous();
  // The original's scales: the mean distance to the 3 nearest points, at least 1e-7^(1/2)
  // (its clamp of the squared distance), the same on every axis.
  const torch::Tensor dist = mean_neighbour_distance(pos, 3).clamp_min(std::sqrt(1e-7));
  torch::Tensor quats = torch::zeros({n, 4});
  quats.select(1, 0).fill_(1);
  register_all(pos.clone(), torch::log(dist).unsqueeze(1).repeat({1, 3}), quats,
               torch::full({n}, static_cast<float>(logit(initial_opacity))),
               ((points.colors.to(torch::kFloat32) - 0.5) / kShY00).unsqueeze(1).contiguous(),
               torch::zeros({n, kRestCoefficients, 3}));
}

GaussianModel::GaussianModel(const GaussianCloud& c) {
  const int64_t n = c.count;
  auto from = [&](const std::vector<float>& v, std::vector<int64_t> shape) {
    return torch::from_blob(const_cast<float*>(v.data()), shape, torch::kFloat32).clone();
  };
  const torch::Tensor sh = from(c.sh, {n, kGaussianShCoefficients, 3});
  register_all(from(c.positions, {n, 3}), from(c.log_scales, {n, 3}), from(c.rotations, {n, 4}),
               from(c.opacity_logits, {n}), sh.narrow(1, 0, 1).contiguous(),
               sh.narrow(1, 1, kRestCoefficients).contiguous());
}

void GaussianModel::register_all(torch::Tensor means, torch::Tensor log_scales, torch::Tensor quats,
                                 torch::Tensor opacity_logits, torch::Tensor sh_dc,
                                 torch::Tensor sh_rest) {
  m_means = register_parameter("means", means.contiguous());
  m_log_scales = register_parameter("log_scales", log_scales.contiguous());
  m_quats = register_parameter("quats", quats.contiguous());
  m_opacity_logits = register_parameter("opacity_logits", opacity_logits.contiguous());
  m_sh_dc = register_parameter("sh_dc", sh_dc.contiguous());
  m_sh_rest = register_parameter("sh_rest", sh_rest.contiguous());
}

torch::Tensor GaussianModel::colors(const std::array<double, 3>& camera_position, int degree) const {
  const int k = sh_coefficients(degree);
  const torch::Tensor sh = k == 1 ? m_sh_dc : torch::cat({m_sh_dc, m_sh_rest.narrow(1, 0, k - 1)}, 1);
  return sh_to_color(sh, m_means, camera_position, degree);
}

const std::vector<ParamGroupInfo>& GaussianModel::group_infos() {
  static const std::vector<ParamGroupInfo> groups = {{"means", false},     {"scales", false},
                                                     {"quats", false},     {"opacities", false},
                                                     {"sh_dc", false},     {"sh_rest", false}};
  return groups;
}

std::vector<torch::Tensor> GaussianModel::all_parameters() const {
  return {m_means, m_log_scales, m_quats, m_opacity_logits, m_sh_dc, m_sh_rest};
}

std::vector<ParamGroup> GaussianModel::parameter_groups(double scene_scale) {
  std::vector<ParamGroup> out;
  const std::vector<torch::Tensor> params = all_parameters();
  for (size_t i = 0; i < params.size(); ++i) out.push_back({group_infos()[i].name, {params[i]}, false});
  out[0].lr_scale = scene_scale;
  return out;
}

GaussianCloud GaussianModel::to_cloud(int degree) const {
  torch::NoGradGuard no_grad;
  GaussianCloud c;
  c.resize(count());
  c.sh_degree = degree;
  auto copy = [](const torch::Tensor& t, std::vector<float>& v) {
    const torch::Tensor x = t.detach().contiguous();
    std::copy(x.data_ptr<float>(), x.data_ptr<float>() + x.numel(), v.begin());
  };
  copy(m_means, c.positions);
  copy(m_log_scales, c.log_scales);
  copy(m_quats, c.rotations);
  copy(m_opacity_logits, c.opacity_logits);
  torch::Tensor sh = torch::cat({m_sh_dc, m_sh_rest}, 1);
  // Bands above the degree in use were never trained: written as zeros.
  if (degree < kMaxGaussianShDegree) sh.narrow(1, sh_coefficients(degree), kGaussianShCoefficients - sh_coefficients(degree)).zero_();
  copy(sh, c.sh);
  return c;
}

std::string GaussianModel::to_string() const {
  return format("{} Gaussians", count());
}

torch::Tensor mean_neighbour_distance(const torch::Tensor& points_in, int k) {
  NR_CHECK_SHAPE(points_in, -1, 3);
  NR_CHECK(k, >=, 1);
  const torch::Tensor points = points_in.to(torch::kFloat32).contiguous();
  const int64_t n = points.size(0);
  torch::Tensor out = torch::zeros({n});
  if (n < 2) return out;
  const float* p = points.data_ptr<float>();
  // A uniform grid with about 2 points per cell over the points' bounds.
  float lo[3], hi[3];
  for (int a = 0; a < 3; ++a) {
    lo[a] = hi[a] = p[a];
    for (int64_t i = 1; i < n; ++i) {
      lo[a] = std::min(lo[a], p[3 * i + a]);
      hi[a] = std::max(hi[a], p[3 * i + a]);
    }
  }
  double volume = 1;
  for (int a = 0; a < 3; ++a) volume *= std::max(1e-12, double(hi[a] - lo[a]));
  const double cell = std::max(1e-9, std::cbrt(volume * 2 / static_cast<double>(n)));
  int dims[3];
  for (int a = 0; a < 3; ++a)
    dims[a] = static_cast<int>(std::clamp((hi[a] - lo[a]) / cell, 1.0, 1024.0));
  auto cell_of = [&](const float* q, int a) {
    return std::clamp(static_cast<int>((q[a] - lo[a]) / (hi[a] - lo[a] + 1e-30) * dims[a]), 0, dims[a] - 1);
  };
  const int64_t n_cells = int64_t(dims[0]) * dims[1] * dims[2];
  std::vector<int64_t> start(static_cast<size_t>(n_cells + 1), 0), order(static_cast<size_t>(n));
  std::vector<int64_t> cell_index(static_cast<size_t>(n));
  for (int64_t i = 0; i < n; ++i) {
    const float* q = p + 3 * i;
    cell_index[i] = (int64_t(cell_of(q, 2)) * dims[1] + cell_of(q, 1)) * dims[0] + cell_of(q, 0);
    ++start[cell_index[i] + 1];
  }
  for (int64_t c = 0; c < n_cells; ++c) start[c + 1] += start[c];
  {
    std::vector<int64_t> cursor(start.begin(), start.end() - 1);
    for (int64_t i = 0; i < n; ++i) order[cursor[cell_index[i]]++] = i;
  }
  float* d = out.data_ptr<float>();
  const double extent[3] = {(hi[0] - lo[0]) / dims[0], (hi[1] - lo[1]) / dims[1], (hi[2] - lo[2]) / dims[2]};
  const double min_extent = std::max(1e-30, std::min({extent[0], extent[1], extent[2]}));
  parallel_for(n, 1024, [&](int64_t begin, int64_t end, int) {
    std::vector<float> best;
    for (int64_t i = begin; i < end; ++i) {
      const float* q = p + 3 * i;
      const int c[3] = {cell_of(q, 0), cell_of(q, 1), cell_of(q, 2)};
      best.assign(static_cast<size_t>(k), std::numeric_limits<float>::infinity());
      // Shells of cells around the point's own, until the k-th distance found is within the
      // distance every unvisited cell is from the point.
      for (int r = 0;; ++r) {
        for (int z = c[2] - r; z <= c[2] + r; ++z)
          for (int y = c[1] - r; y <= c[1] + r; ++y)
            for (int x = c[0] - r; x <= c[0] + r; ++x) {
              if (std::max({std::abs(x - c[0]), std::abs(y - c[1]), std::abs(z - c[2])}) != r) continue;
              if (x < 0 || y < 0 || z < 0 || x >= dims[0] || y >= dims[1] || z >= dims[2]) continue;
              const int64_t cc = (int64_t(z) * dims[1] + y) * dims[0] + x;
              for (int64_t s = start[cc]; s < start[cc + 1]; ++s) {
                const int64_t j = order[s];
                if (j == i) continue;
                float dd = 0;
                for (int a = 0; a < 3; ++a) dd += (p[3 * j + a] - q[a]) * (p[3 * j + a] - q[a]);
                if (dd < best.back()) {
                  best.back() = dd;
                  std::sort(best.begin(), best.end());
                }
              }
            }
        const bool all_cells = r > std::max({dims[0], dims[1], dims[2]});
        if (all_cells || (std::isfinite(best.back()) && best.back() <= r * min_extent * r * min_extent)) break;
      }
      double sum = 0;
      int found = 0;
      for (float b : best)
        if (std::isfinite(b)) {
          sum += std::sqrt(double(b));
          ++found;
        }
      d[i] = found > 0 ? static_cast<float>(sum / found) : 0.f;
    }
  });
  return out;
}

}  // namespace nrlab::neural
