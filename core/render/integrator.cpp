#include "core/render/integrator.h"

#include "core/config/config.h"

namespace nrlab {

void Integrator::li_batch(std::span<const Ray> rays, std::span<Sampler* const> samplers,
                          const RenderContext& ctx, IntegratorCounters& counters,
                          std::span<LiSample> out) const {
  for (size_t i = 0; i < rays.size(); ++i) out[i] = li(rays[i], *samplers[i], ctx, counters);
}

Image Integrator::to_display(const Image& mean, const ToneMapOptions& tone_map) const {
  return nrlab::to_display(mean, tone_map);
}

void IntegratorCounters::add(const IntegratorCounters& o) {
  camera_rays += o.camera_rays;
  secondary_rays += o.secondary_rays;
  shadow_rays += o.shadow_rays;
  bounces += o.bounces;
  light_samples += o.light_samples;
  emitter_hits += o.emitter_hits;
  refraction_checks += o.refraction_checks;
  refraction_events += o.refraction_events;
  rr_terminated += o.rr_terminated;
  bsdf_failures += o.bsdf_failures;
}

IntegratorRegistry& integrator_registry() {
  static IntegratorRegistry registry("integrator");
  return registry;
}

std::unique_ptr<Integrator> create_integrator(const Config& cfg) {
  std::string type = cfg.get<std::string>("type", "path");
  return integrator_registry().get(type, cfg.where("type"), cfg.path_of("type")).factory(cfg);
}

}  // namespace nrlab
