// nrlab-test-labels: statistical
// The directional albedo estimated by sampling (the mean of f |cos| / pdf over sample(),
// counting delta and failed samples as 0) agrees with a deterministic adaptive quadrature of
// f |cos| over the sphere, for every representative material at grazing, oblique, normal and
// (two-sided, inside) incidence, per colour channel, in radiance mode. This catches a sampler
// that misses part of f's support, and an f / pdf ratio that does not match the density the
// samples really have.
//
// Tolerance: kZ standard errors of the mean (sample variance, kSamples samples: the weights
// are bounded, so the CLT holds) plus the quadrature's error estimate. kZ = 5 gives a two-sided
// false-failure probability of 5.7e-7 per comparison; over the ~600 comparisons of this file
// (Bonferroni) below 4e-4. Fixed seeds make the outcome deterministic.
#include <cmath>

#include "core/bsdf/bsdf.h"
#include "core/sampling/pcg32.h"
#include "tests/core/bsdf/bsdf_test_util.h"
#include "tests/testing/testing.h"

namespace nrlab::testing {
namespace {

constexpr int kSamples = 100'000;
constexpr double kZ = 5;

std::vector<MaterialCase> cases() {
  std::vector<MaterialCase> c;
  for (MaterialCase& mc : all_representative_materials())
    if (flags(bxdf_of(mc.material)) & (kBxdfDiffuse | kBxdfGlossy)) c.push_back(std::move(mc));
  return c;
}

class SampledAlbedo : public ::testing::TestWithParam<MaterialCase> {};

TEST_P(SampledAlbedo, MatchesQuadrature) {
  const MaterialCase& mc = GetParam();
  const Bxdf b = bxdf_of(mc.material);
  const bool solid_transmissive = (flags(b) & kBxdfTransmission) && !mc.material.thin_walled;
  std::vector<float> cosines{1.f, 0.7f, 0.3f, 0.05f, -0.6f};
  if (solid_transmissive) cosines.insert(cosines.end(), {-0.3f, -0.9f});
  Pcg32 rng(42, std::hash<std::string>{}(mc.name));
  for (float c : cosines) {
    const Vec3f wo = direction(c);
    // Sampling estimate: mean and variance of the weights of non-delta samples.
    Vec3d sum(0.0), sum2(0.0);
    for (int k = 0; k < kSamples; ++k) {
      const float uc = rng.next_float(), u0 = rng.next_float();
      const auto s = sample(b, wo, uc, Vec2f(u0, rng.next_float()), TransportMode::Radiance);
      if (!s || s->specular()) continue;
      const Vec3d w = Vec3d(s->f) * (std::abs(static_cast<double>(s->wi.z)) / s->pdf);
      sum += w;
      sum2 += w * w;
    }
    for (int ch = 0; ch < 3; ++ch) {
      const double mean = sum[ch] / kSamples;
      const double var = std::max(0.0, sum2[ch] / kSamples - mean * mean);
      const Quadrature q = non_delta_albedo(b, wo, TransportMode::Radiance, ch, 1e-4);
      const double tolerance = kZ * std::sqrt(var / kSamples) + q.error + 1e-6;
      EXPECT_NEAR(mean, q.value, tolerance)
          << mc.name << " cos " << c << " channel " << ch << " (quadrature error " << q.error
          << ", standard error " << std::sqrt(var / kSamples) << ")";
    }
  }
}

INSTANTIATE_TEST_SUITE_P(All, SampledAlbedo, ::testing::ValuesIn(cases()),
                         [](const ::testing::TestParamInfo<MaterialCase>& p) {
                           return p.param.name;
                         });

}  // namespace
}  // namespace nrlab::testing
