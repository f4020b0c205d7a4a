#include "neural/train/method.h"

#include "core/base/check.h"
#include "core/base/stats.h"

namespace nrlab::neural {

MethodRegistry& methods() {
  static MethodRegistry registry("method");
  return registry;
}

RowChange remap_rows(torch::Tensor param, std::vector<int64_t> source, const torch::Tensor& added) {
  NR_CHECK(param.dim(), >=, 1);
  const int64_t old_rows = param.size(0);
  int64_t n_new = 0;
  for (int64_t s : source) {
    NR_CHECK_MSG(s >= -1 && s < old_rows, "remap_rows: source row {} of {} rows", s, old_rows);
    n_new += s < 0 ? 1 : 0;
  }
  NR_CHECK_MSG(n_new == 0 || (added.defined() && added.size(0) == n_new),
               "remap_rows: {} new rows but {} given", n_new, added.defined() ? added.size(0) : 0);
  std::vector<int64_t> shape = param.sizes().vec();
  shape[0] = static_cast<int64_t>(source.size());
  torch::NoGradGuard no_grad;
  torch::Tensor rows = torch::empty(shape, param.options().requires_grad(false));
  std::vector<int64_t> kept_at, kept_from, new_at;
  for (int64_t i = 0; i < static_cast<int64_t>(source.size()); ++i) {
    const int64_t s = source[static_cast<size_t>(i)];
    if (s >= 0) {
      kept_at.push_back(i);
      kept_from.push_back(s);
    } else {
      new_at.push_back(i);
    }
  }
  auto index = [](const std::vector<int64_t>& v) { return torch::tensor(v, torch::kInt64); };
  if (!kept_at.empty())
    rows.index_copy_(0, index(kept_at), param.detach().index_select(0, index(kept_from)));
  if (!new_at.empty()) rows.index_copy_(0, index(new_at), added.detach().to(rows.scalar_type()));
  param.set_data(rows);
  param.mutable_grad() = torch::Tensor();
  return {param, std::move(source)};
}

Method::Method() {
  counter("methods.built").add(1);
}

std::unique_ptr<MethodOptions> read_method(const Config& cfg) {
  const std::string name = cfg.require<std::string>("method");
  return methods().get(name, cfg.where("method"), cfg.path_of("method")).factory(cfg);
}

std::unique_ptr<Method> create_method(const Config& cfg) {
  std::unique_ptr<MethodOptions> options = read_method(cfg);
  options->prepare_data();
  return options->build();
}

std::vector<ParamGroup> grid_and_network_groups(torch::nn::Module& model,
                                                const std::vector<torch::Tensor>& grid_params) {
  ParamGroup grid{"grid", grid_params, true};
  ParamGroup net{"network", {}, false};
  for (const auto& p : model.parameters()) {
    bool in_grid = false;
    for (const auto& g : grid.params) in_grid |= g.is_same(p);
    if (!in_grid) net.params.push_back(p);
  }
  return {std::move(grid), std::move(net)};
}

}  // namespace nrlab::neural
