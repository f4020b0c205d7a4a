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
  m_dimension = std::max(dimension, 2);
}

uint32_t SobolSampler::shuffled_index(uint64_t dimension_seed) const {
  const auto i = static_cast<uint32_t>(m_sample_index);
  // With spp = 2^m, a nested scramble of the m-bit index is a permutation of [0, spp) at a
  // fraction of permutation_element's cost; any other spp takes the general permutation.
  if (m_log2_spp == 0) return 0;
  if (m_log2_spp > 0)
    return fast_owen_scramble_base2(i << (32 - m_log2_spp), dimension_seed) >> (32 - m_log2_spp);
  return permutation_element(i, static_cast<uint32_t>(m_config.spp), dimension_seed);
}

namespace {
/// The seed of one dimension of one pixel sample: one mix of the pixel's hash.
uint64_t dimension_seed(uint64_t pixel_hash, int dimension) {
  return mix_bits(pixel_hash ^ (static_cast<uint64_t>(dimension) * 0x9e3779b97f4a7c15ull));
}
// The scrambler mixes its seed again, so the coordinates' seeds differ by constants.
constexpr uint64_t kSeedX = 0x5bd1e9955bd1e995ull, kSeedY = 0xc2b2ae3d27d4eb4full;
}  // namespace

float SobolSampler::get_1d() {
  // Shuffle which of the first spp points this sample gets, then scramble the point.
  const uint64_t h = dimension_seed(m_pixel_hash, m_dimension++);
  return sobol_sample(shuffled_index(h), 0, h ^ kSeedX);
}

Vec2f SobolSampler::sample_2d(int dimension) const {
  // One shuffled index for both coordinates keeps the pair a (0, 2)-sequence; each coordinate
  // gets its own scramble.
  const uint64_t h = dimension_seed(m_pixel_hash, dimension);
  const uint32_t index = shuffled_index(h);
  return {sobol_sample(index, 0, h ^ kSeedX), sobol_sample(index, 1, h ^ kSeedY)};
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
