#include "core/config/config.h"
#include "core/sampling/samplers.h"

namespace nrlab {

namespace {
/// Dimensions reserved per pixel sample in its PCG32 stream (as in pbrt-v4): a sample that
/// draws more would run into the next sample's numbers.
constexpr int64_t kDimensionsPerSample = 65536;
}  // namespace

IndependentSampler::IndependentSampler(SamplerConfig config) : m_config(config) {}

std::unique_ptr<Sampler> IndependentSampler::from_config(const Config& cfg) {
  return std::make_unique<IndependentSampler>(SamplerConfig::from_config(cfg));
}

void IndependentSampler::start_pixel_sample(Vec2i pixel, int sample_index, int dimension) {
  NR_DCHECK(sample_index, >=, 0);
  NR_DCHECK(dimension, <, kDimensionsPerSample);
  m_pixel_rng.set_stream(hash(pixel, m_config.seed));
  m_pixel_rng.advance(sample_index * kDimensionsPerSample);
  m_rng = m_pixel_rng;
  m_rng.advance(std::max(dimension, 2));
}

float IndependentSampler::get_1d() {
  return m_rng.next_float();
}

Vec2f IndependentSampler::get_2d() {
  float x = m_rng.next_float();  // two statements: argument evaluation order is unspecified
  float y = m_rng.next_float();
  return {x, y};
}

Vec2f IndependentSampler::get_pixel_2d() {
  Pcg32 rng = m_pixel_rng;
  float x = rng.next_float();
  float y = rng.next_float();
  return {x, y};
}

std::unique_ptr<Sampler> IndependentSampler::clone() const {
  return std::make_unique<IndependentSampler>(*this);
}

std::string IndependentSampler::to_string() const {
  return format("IndependentSampler[spp={}, seed={}]", m_config.spp, m_config.seed);
}

}  // namespace nrlab
