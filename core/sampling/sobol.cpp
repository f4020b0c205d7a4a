#include "core/config/config.h"
#include "core/sampling/lowdiscrepancy.h"
#include "core/sampling/samplers.h"

namespace nrlab {

SobolSampler::SobolSampler(SamplerConfig config) : m_config(config) {}

std::unique_ptr<Sampler> SobolSampler::from_config(const Config& cfg) {
  return std::make_unique<SobolSampler>(SamplerConfig::from_config(cfg));
}

void SobolSampler::start_pixel_sample(Vec2i pixel, int sample_index, int dimension) {
  // The shuffle is a permutation of the spp sample indices.
  NR_CHECK(sample_index, >=, 0);
  NR_CHECK(sample_index, <, m_config.spp);
  m_pixel = pixel;
  m_sample_index = sample_index;
  m_dimension = std::max(dimension, 2);
}

float SobolSampler::get_1d() {
  // Shuffle which of the first spp points this sample gets, then scramble the point.
  uint64_t h = hash(m_pixel, m_dimension, m_config.seed);
  ++m_dimension;
  uint32_t index = permutation_element(static_cast<uint32_t>(m_sample_index),
                                       static_cast<uint32_t>(m_config.spp), h);
  return sobol_sample(index, 0, hash(h, 0));
}

Vec2f SobolSampler::sample_2d(int dimension) const {
  // One shuffled index for both coordinates keeps the pair a (0, 2)-sequence; each coordinate
  // gets its own scramble.
  uint64_t h = hash(m_pixel, dimension, m_config.seed);
  uint32_t index = permutation_element(static_cast<uint32_t>(m_sample_index),
                                       static_cast<uint32_t>(m_config.spp), h);
  return {sobol_sample(index, 0, hash(h, 0)), sobol_sample(index, 1, hash(h, 1))};
}

Vec2f SobolSampler::get_2d() {
  Vec2f p = sample_2d(m_dimension);
  m_dimension += 2;
  return p;
}

Vec2f SobolSampler::get_pixel_2d() {
  return sample_2d(0);
}

std::unique_ptr<Sampler> SobolSampler::clone() const {
  return std::make_unique<SobolSampler>(*this);
}

std::string SobolSampler::to_string() const {
  return format("SobolSampler[spp={}, seed={}]", m_config.spp, m_config.seed);
}

}  // namespace nrlab
