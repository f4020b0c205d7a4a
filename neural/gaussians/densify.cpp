#include "neural/gaussians/densify.h"

#include <cmath>

#include "core/base/check.h"
#include "core/base/error.h"
#include "core/base/format.h"
#include "neural/gaussians/rasterize.h"
#include "neural/interop.h"

namespace nrlab::neural {

DensifyOptions DensifyOptions::from_config(const Config& cfg) {
  DensifyOptions o;
  o.start = cfg.get<int64_t>("start", o.start);
  o.stop = cfg.get<int64_t>("stop", o.stop);
  o.every = cfg.get<int64_t>("every", o.every);
  o.reset_every = cfg.get<int64_t>("reset_every", o.reset_every);
  o.grad_threshold = cfg.get<double>("grad_threshold", o.grad_threshold);
  o.grow_scale = cfg.get<double>("grow_scale", o.grow_scale);
  o.prune_opacity = cfg.get<double>("prune_opacity", o.prune_opacity);
  o.prune_scale = cfg.get<double>("prune_scale", o.prune_scale);
  o.max_count = cfg.get<int64_t>("max_count", o.max_count);
  if (o.start < 0) cfg.fail("start", "must be >= 0");
  if (o.stop < o.start) cfg.fail("stop", format("must be >= densify.start ({})", o.start));
  if (o.every < 1) cfg.fail("every", "must be >= 1");
  if (o.reset_every < 0) cfg.fail("reset_every", "must be >= 0 (0 = never)");
  if (!(o.grad_threshold > 0)) cfg.fail("grad_threshold", "must be > 0");
  if (!(o.grow_scale > 0)) cfg.fail("grow_scale", "must be > 0");
  if (!(o.prune_opacity >= 0 && o.prune_opacity < 0.5)) cfg.fail("prune_opacity", "must be in [0, 0.5)");
  if (!(o.prune_scale > 0)) cfg.fail("prune_scale", "must be > 0");
  if (o.max_count < 0) cfg.fail("max_count", "must be >= 0 (0 = no cap)");
  return o;
}

std::string DensifyOptions::to_string() const {
  return format("densify every {} steps in [{}, {}), gradient > {}, reset every {}{}", every, start,
                stop, grad_threshold, reset_every,
                max_count > 0 ? format(", at most {} Gaussians", max_count) : std::string());
}

void DensifyStrategy::ensure_size(int64_t n) {
  if (!m_grad_sum.defined() || m_grad_sum.size(0) != n) {
    m_grad_sum = torch::zeros({n}, torch::kFloat64);
    m_views = torch::zeros({n}, torch::kInt64);
  }
}

void DensifyStrategy::accumulate(const torch::Tensor& radii, const torch::Tensor& mean2d_grad,
                                 int width, int height) {
  const int64_t n = radii.size(0);
  NR_CHECK_SHAPE(mean2d_grad, n, 2);
  ensure_size(n);
  torch::NoGradGuard no_grad;
  // The original measures the gradient in normalized device coordinates: pixels x (size / 2).
  const torch::Tensor g = mean2d_grad.to(torch::kFloat64) *
                          torch::tensor({0.5 * width, 0.5 * height}, torch::kFloat64);
  const torch::Tensor seen = radii > 0;
  m_grad_sum += torch::where(seen, g.norm(2, 1), torch::zeros({n}, torch::kFloat64));
  m_views += seen.to(torch::kInt64);
}

namespace {

std::vector<int64_t> to_vector(const torch::Tensor& t) {
  const torch::Tensor c = t.to(torch::kInt64).contiguous();
  return {c.data_ptr<int64_t>(), c.data_ptr<int64_t>() + c.numel()};
}

}  // namespace

std::vector<RowChange> DensifyStrategy::grow_and_prune(GaussianModel& model, bool prune_large,
                                                       uint64_t generator_seed) {
  torch::NoGradGuard no_grad;
  const int64_t n = model.count();
  ensure_size(n);
  m_last = {};
  m_last.before = n;
  const torch::Tensor mean_grad = m_grad_sum / m_views.clamp_min(1).to(torch::kFloat64);
  const torch::Tensor max_scale = torch::exp(model.log_scales()).amax(1);
  torch::Tensor grow = mean_grad > m_options.grad_threshold;
  // The cap: only the steepest candidates grow (a clone or a split adds one Gaussian).
  if (m_options.max_count > 0) {
    const int64_t room = std::max<int64_t>(0, m_options.max_count - n);
    const torch::Tensor candidates = torch::nonzero(grow).view({-1});
    if (candidates.size(0) > room) {
      const torch::Tensor order = torch::argsort(mean_grad.index_select(0, candidates), 0, true);
      grow = torch::zeros_like(grow);
      grow.index_fill_(0, candidates.index_select(0, order.narrow(0, 0, room)), true);
    }
  }
  const torch::Tensor small = max_scale <= m_options.grow_scale * m_scene_scale;
  const torch::Tensor clone = grow & small, split = grow & ~small;
  const torch::Tensor keep_idx = torch::nonzero(~split).view({-1});
  const torch::Tensor clone_idx = torch::nonzero(clone).view({-1});
  const torch::Tensor split_idx = torch::nonzero(split).view({-1});
  m_last.cloned = clone_idx.size(0);
  m_last.split = split_idx.size(0);

  // Every parameter as kept rows, clones, then two children per split Gaussian.
  const torch::Tensor split_twice = split_idx.repeat({2});
  std::vector<torch::Tensor> grown;
  const std::vector<torch::Tensor> params = model.all_parameters();
  for (size_t p = 0; p < params.size(); ++p)
    grown.push_back(torch::cat({params[p].index_select(0, keep_idx), params[p].index_select(0, clone_idx),
                                params[p].index_select(0, split_twice)}));
  const int64_t n_keep = keep_idx.size(0), n_clone = clone_idx.size(0);
  if (split_twice.size(0) > 0) {
    // Children: positions drawn from the parent Gaussian, scales shrunk by 1.6 (the original's).
    auto gen = at::make_generator<at::CPUGeneratorImpl>(generator_seed);
    const torch::Tensor scales = torch::exp(params[1].index_select(0, split_twice));
    const torch::Tensor local = torch::randn({split_twice.size(0), 3}, gen) * scales;
    const torch::Tensor offset = torch::bmm(quaternion_rotations(params[2].index_select(0, split_twice)),
                                            local.unsqueeze(2)).squeeze(2);
    const int64_t at = n_keep + n_clone;
    grown[0].narrow(0, at, split_twice.size(0)) += offset;
    grown[1].narrow(0, at, split_twice.size(0)) -= std::log(1.6);
  }
  torch::Tensor source = torch::cat({keep_idx, torch::full({n_clone + split_twice.size(0)}, -1, torch::kInt64)});

  // Prune the grown set.
  torch::Tensor prune = torch::sigmoid(grown[3]) < m_options.prune_opacity;
  if (prune_large) prune |= torch::exp(grown[1]).amax(1) > m_options.prune_scale * m_scene_scale;
  const torch::Tensor kept = torch::nonzero(~prune).view({-1});
  m_last.pruned = prune.sum().item<int64_t>();
  source = source.index_select(0, kept);
  const torch::Tensor is_new = source < 0;
  const std::vector<int64_t> sources = to_vector(source);
  std::vector<RowChange> changes;
  for (size_t p = 0; p < params.size(); ++p) {
    const torch::Tensor rows = grown[p].index_select(0, kept);
    changes.push_back(remap_rows(params[p], sources, rows.index({is_new})));
  }
  m_last.after = model.count();
  // The statistics restart after every densification.
  m_grad_sum = torch::zeros({m_last.after}, torch::kFloat64);
  m_views = torch::zeros({m_last.after}, torch::kInt64);
  return changes;
}

std::vector<RowChange> DensifyStrategy::reset_opacities(GaussianModel& model) {
  torch::NoGradGuard no_grad;
  const double cap = 2 * m_options.prune_opacity;
  const torch::Tensor logits = model.opacity_logits().clamp_max(std::log(cap / (1 - cap)));
  // Every row "new": the opacities' moments restart, as in the original.
  return {remap_rows(model.opacity_logits(), std::vector<int64_t>(static_cast<size_t>(model.count()), -1), logits)};
}

std::vector<RowChange> DensifyStrategy::step(int64_t step, GaussianModel& model, uint64_t generator_seed) {
  std::vector<RowChange> changes;
  const DensifyOptions& o = m_options;
  if (step > o.start && step < o.stop && step % o.every == 0)
    changes = grow_and_prune(model, o.reset_every > 0 && step > o.reset_every, generator_seed);
  if (o.reset_every > 0 && step > 0 && step < o.stop && step % o.reset_every == 0)
    for (RowChange& c : reset_opacities(model)) changes.push_back(std::move(c));
  return changes;
}

std::vector<std::pair<std::string, torch::Tensor>> DensifyStrategy::state() const {
  return {{"densify_grad_sum", m_grad_sum}, {"densify_views", m_views}};
}

void DensifyStrategy::load_state(const std::vector<std::pair<std::string, torch::Tensor>>& state,
                                 int64_t rows, const std::string& file) {
  for (const auto& [k, t] : state) {
    if (k != "densify_grad_sum" && k != "densify_views") continue;
    if (t.dim() != 1 || t.size(0) != rows)
      throw InputError(file, format("its {} has {} rows but the model {} Gaussians", k, t.numel(), rows));
    (k == "densify_grad_sum" ? m_grad_sum : m_views) =
        t.to(k == "densify_grad_sum" ? torch::kFloat64 : torch::kInt64).clone();
  }
}

}  // namespace nrlab::neural
