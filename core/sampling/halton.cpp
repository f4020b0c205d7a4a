#include "core/config/config.h"
#include "core/sampling/lowdiscrepancy.h"
#include "core/sampling/samplers.h"

namespace nrlab {

HaltonSampler::HaltonSampler(SamplerConfig config) : m_config(config) {}

std::unique_ptr<Sampler> HaltonSampler::from_config(const Config& cfg) {
  return std::make_unique<HaltonSampler>(SamplerConfig::from_config(cfg));
}

void HaltonSampler::start_pixel_sample(Vec2i pixel, int sample_index, int dimension) {
  NR_DCHECK(sample_index, >=, 0);
  m_pixel = pixel;
  m_sample_index = sample_index;
  m_dimension = std::max(dimension, 2);
}

float HaltonSampler::sample_dimension(int dimension) const {
  // Past the last prime the bases repeat; the scramble seed still differs per dimension.
  int base = prime(dimension % kPrimeCount);
  return owen_scrambled_radical_inverse(base, static_cast<uint64_t>(m_sample_index),
                                        hash(m_pixel, dimension, m_config.seed));
}

float HaltonSampler::get_1d() {
  return sample_dimension(m_dimension++);
}

Vec2f HaltonSampler::get_2d() {
  Vec2f p{sample_dimension(m_dimension), sample_dimension(m_dimension + 1)};
  m_dimension += 2;
  return p;
}

Vec2f HaltonSampler::get_pixel_2d() {
  return {sample_dimension(0), sample_dimension(1)};
}

std::unique_ptr<Sampler> HaltonSampler::clone() const {
  return std::make_unique<HaltonSampler>(*this);
}

std::string HaltonSampler::to_string() const {
  return format("HaltonSampler[spp={}, seed={}]", m_config.spp, m_config.seed);
}

}  // namespace nrlab
