#include "core/sampling/sampler.h"

#include "core/config/config.h"
#include "core/sampling/samplers.h"

namespace nrlab {

SamplerConfig SamplerConfig::from_config(const Config& cfg) {
  SamplerConfig c;
  c.spp = cfg.get<int>("spp", c.spp);
  if (c.spp <= 0) cfg.fail("spp", format("samples per pixel must be positive, got {}", c.spp));
  c.seed = cfg.get<uint64_t>("seed", c.seed);
  return c;
}

void register_builtin_samplers(SamplerRegistry& registry) {
  registry.add("independent", "uniform random numbers (PCG32 stream per pixel sample)",
               &IndependentSampler::from_config);
  registry.add("stratified", "jittered strata, decorrelated per dimension (key: jitter)",
               &StratifiedSampler::from_config);
  registry.add("halton", "Owen-scrambled Halton sequence per pixel", &HaltonSampler::from_config);
  registry.add("sobol", "padded Owen-scrambled Sobol (0,2)-sequence", &SobolSampler::from_config);
}

SamplerRegistry& sampler_registry() {
  static SamplerRegistry registry("sampler");
  return registry;
}

std::unique_ptr<Sampler> create_sampler(const Config& cfg) {
  std::string type = cfg.get<std::string>("type", "independent");
  return sampler_registry().get(type, cfg.where("type"), cfg.path_of("type")).factory(cfg);
}

}  // namespace nrlab
