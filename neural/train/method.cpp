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

}  // namespace nrlab::neural
