#include <bit>

#include "core/config/config.h"
#include "core/sampling/lowdiscrepancy.h"
#include "core/sampling/samplers.h"

namespace nrlab {

SobolSampler::SobolSampler(SamplerConfig config) : m_config(config) {
  if (config.spp > 0 && std::has_single_bit(static_cast<uint32_t>(config.spp)))
    m_log2_spp = std::countr_zero(static_cast<uint32_t>(config.spp));
}

std::unique_ptr<Sampler> SobolSampler::from_config(const Config& cfg) {
  return std::make_unique<SobolSampler>(SamplerConfig::from_config(cfg));
}

void SobolSampler::start_pixel_sample(Vec2i pixel, int sample_index, int dimension) {
  // The shuffle is a permutation of the spp sample indices.
  NR_CHECK(sample_index, >=, 0);
  NR_CHECK(sample_index, <, m_config.spp);
  m_pixel_hash = hash(pixel, m_config.seed);
  m_sample_index = sample_index;
  if (m_log2_spp > 0)
    m_index_reversed = reverse_bits(static_cast<uint32_t>(sample_index) << (32 - m_log2_spp));
  m_dimension = std::max(dimension, 2);
}

std::unique_ptr<Sampler> SobolSampler::clone() const {
  return std::make_unique<SobolSampler>(*this);
}

std::string SobolSampler::to_string() const {
  return format("SobolSampler[spp={}, seed={}]", m_config.spp, m_config.seed);
}

}  // namespace nrlab
