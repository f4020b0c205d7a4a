#include <cmath>

#include "core/config/config.h"
#include "core/sampling/lowdiscrepancy.h"
#include "core/sampling/samplers.h"

namespace nrlab {

namespace {
/// As in IndependentSampler: PCG32 steps reserved per pixel sample for the jitter offsets.
constexpr int64_t kDimensionsPerSample = 65536;

/// (stratum + offset) / n as a float in [0, 1): in float, n - 1 + kOneMinusEpsilon rounds up
/// to n, so compute in double and keep the result below 1.
float stratum_point(int stratum, float offset, int n) {
  double v = (stratum + static_cast<double>(offset)) / n;
  return std::min(static_cast<float>(v), kOneMinusEpsilon);
}
}  // namespace

StratifiedSampler::StratifiedSampler(SamplerConfig config, bool jitter)
    : m_config(config), m_jitter(jitter) {
  NR_CHECK(config.spp, >, 0);
  // The most square grid: x the largest divisor of spp that is at most sqrt(spp).
  for (int x = 1; x * x <= config.spp; ++x)
    if (config.spp % x == 0) m_x_strata = x;
  m_y_strata = config.spp / m_x_strata;
}

std::unique_ptr<Sampler> StratifiedSampler::from_config(const Config& cfg) {
  SamplerConfig c = SamplerConfig::from_config(cfg);
  bool jitter = cfg.get<bool>("jitter", true);
  return std::make_unique<StratifiedSampler>(c, jitter);
}

void StratifiedSampler::start_pixel_sample(Vec2i pixel, int sample_index, int dimension) {
  // Strata are a permutation of the spp sample indices, so an index outside them has none.
  NR_CHECK(sample_index, >=, 0);
  NR_CHECK(sample_index, <, m_config.spp);
  NR_DCHECK(dimension, <, kDimensionsPerSample);
  m_pixel = pixel;
  m_sample_index = sample_index;
  m_dimension = std::max(dimension, 2);
  m_pixel_rng.set_stream(hash(pixel, m_config.seed));
  m_pixel_rng.advance(sample_index * kDimensionsPerSample);
  m_rng = m_pixel_rng;
  m_rng.advance(m_dimension);
}

float StratifiedSampler::get_1d() {
  // This dimension's permutation assigns the pixel's sample indices to the spp 1D strata.
  auto n = static_cast<uint32_t>(m_config.spp);
  auto stratum = permutation_element(static_cast<uint32_t>(m_sample_index), n,
                                     hash(m_pixel, m_dimension, m_config.seed));
  float offset = m_jitter ? m_rng.next_float() : 0.5f;
  ++m_dimension;
  return stratum_point(static_cast<int>(stratum), offset, m_config.spp);
}

Vec2f StratifiedSampler::get_2d() {
  Vec2f p = sample_2d(m_dimension, m_rng);
  m_dimension += 2;
  return p;
}

Vec2f StratifiedSampler::get_pixel_2d() {
  Pcg32 rng = m_pixel_rng;
  return sample_2d(0, rng);
}

Vec2f StratifiedSampler::sample_2d(int dimension, Pcg32& rng) const {
  auto n = static_cast<uint32_t>(m_config.spp);
  auto stratum = static_cast<int>(permutation_element(static_cast<uint32_t>(m_sample_index), n,
                                                      hash(m_pixel, dimension, m_config.seed)));
  float dx = 0.5f, dy = 0.5f;
  if (m_jitter) {
    dx = rng.next_float();
    dy = rng.next_float();
  }
  return {stratum_point(stratum % m_x_strata, dx, m_x_strata),
          stratum_point(stratum / m_x_strata, dy, m_y_strata)};
}

std::unique_ptr<Sampler> StratifiedSampler::clone() const {
  return std::make_unique<StratifiedSampler>(*this);
}

std::string StratifiedSampler::to_string() const {
  return format("StratifiedSampler[spp={} ({}x{}), seed={}, jitter={}]", m_config.spp, m_x_strata,
                m_y_strata, m_config.seed, m_jitter);
}

}  // namespace nrlab
