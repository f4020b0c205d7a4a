#include "core/render/integrator.h"

#include "core/config/config.h"

namespace nrlab {

Image Integrator::to_display(const Image& mean, const ToneMapOptions& tone_map) const {
  return nrlab::to_display(mean, tone_map);
}

void register_builtin_integrators(IntegratorRegistry& registry) {
  register_aov_integrators(registry);
  register_ao_integrator(registry);
}

const IntegratorRegistry& integrator_registry() {
  static const IntegratorRegistry registry = [] {
    IntegratorRegistry r("integrator");
    register_builtin_integrators(r);
    return r;
  }();
  return registry;
}

std::unique_ptr<Integrator> create_integrator(const Config& cfg) {
  std::string type = cfg.get<std::string>("type", "ao");
  return integrator_registry().get(type, cfg.where("type"), cfg.path_of("type")).factory(cfg);
}

}  // namespace nrlab
