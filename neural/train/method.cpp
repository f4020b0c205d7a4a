#include "neural/train/method.h"

namespace nrlab::neural {

const MethodRegistry& methods() {
  static const MethodRegistry registry = [] {
    MethodRegistry r("method");
    register_image_fit_method(r);
    register_nerf_method(r);
    return r;
  }();
  return registry;
}

std::unique_ptr<Method> create_method(const Config& cfg) {
  const std::string name = cfg.require<std::string>("method");
  return methods().get(name, cfg.where("method"), cfg.path_of("method")).factory(cfg);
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
  std::vector<ParamGroup> groups;
  if (!grid.params.empty()) groups.push_back(std::move(grid));
  groups.push_back(std::move(net));
  return groups;
}

}  // namespace nrlab::neural
