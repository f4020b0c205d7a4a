// nrlab-test-labels: statistical
// Chi-square goodness of fit of every BxDF's sample() against its pdf() (tests/testing/chi2.h):
// every representative material of every MaterialType (bsdf_test_util.h), at incident cosines
// 1, 0.7, 0.3, 0.05 (grazing) and -0.6 (from below: the two-sided and inside code paths), plus
// -0.3 (total internal reflection) and -0.9 for solid transmissive materials; and the GGX
// visible-normal sampler on its own, isotropic and anisotropic.
//
// Samples of delta lobes are reported to the harness as failures (they have no density), so
// the histogram is compared with pdf(), which integrates to the probability of a non-delta
// sample. Lobes with alpha < 0.02 are tested in a magnified frame around the specular
// direction (ZoomMap), one test per side of the surface, so that 16 x 32 bins resolve them.
//
// kSamples = 300'000 samples per test (the brief's floor is 2e5; 1e6 would triple the time
// for little extra power at these bin counts). Significance 0.01, Sidak-corrected over all
// kTestCount tests of this file: with fresh seeds, correct code fails this file with
// probability 0.01; the seeds are fixed, so the outcome is deterministic.
#include <cmath>
#include <functional>
#include <string>
#include <tuple>
#include <vector>

#include "core/bsdf/bsdf.h"
#include "tests/core/bsdf/bsdf_test_util.h"
#include "tests/testing/chi2.h"
#include "tests/testing/testing.h"

namespace nrlab::testing {
namespace {

constexpr int64_t kSamples = 300'000;
/// Lobes narrower than this alpha are tested zoomed (bins of pi / 16 = 0.2 rad would hold
/// them in one or two cells).
constexpr float kZoomAlpha = 0.02f;

/// Quadrature of expected counts refined until its error is below this fraction of a cell's
/// Poisson noise (chi2.h): grazing reflection lobes are ~cos_o wide in azimuth and refraction
/// lobes ~(1 - 1/eta) of the reflection width, far below the fixed 0.012 rad sub-cells.
constexpr double kAdaptiveTolerance = 0.05;

/// Which directions a test histograms.
enum class Side { Both, Reflection, Transmission };

/// One chi-square test: a sampler and its pdf over (part of) the sphere, seen through a zoom.
struct Chi2Case {
  std::string name;
  std::function<std::optional<BsdfSample>(const Vec3f& wo, float uc, const Vec2f& u)> sample;
  std::function<float(const Vec3f& wo, const Vec3f& wi)> pdf;
  Vec3f wo;
  Side side = Side::Both;
  ZoomMap zoom;
};

std::string cos_name(float c) {
  std::string s = format("{}", c);
  for (char& ch : s)
    if (ch == '.')
      ch = 'p';
    else if (ch == '-')
      ch = 'm';
  return "cos" + s;
}

bool on_side(Side side, const Vec3f& wo, const Vec3f& wi) {
  switch (side) {
    case Side::Both:
      return true;
    case Side::Reflection:
      return same_hemisphere(wo, wi);
    case Side::Transmission:
      return wo.z * wi.z < 0;
  }
  return true;
}

/// The direction a transmission lobe of `m` is centred on (macroscopic refraction of wo).
Vec3f transmission_center(const Material& m, const Vec3f& wo) {
  if (m.thin_walled) return -wo;
  const auto r = refract(wo, Vec3f(0, 0, 1), m.ior);
  return r ? r->wt : -wo;  // total internal reflection: any centre on that side will do
}

std::vector<Chi2Case> build_cases() {
  std::vector<Chi2Case> cases;
  for (const MaterialCase& mc : all_representative_materials()) {
    const Bxdf bxdf = bxdf_of(mc.material);
    const uint32_t fl = flags(bxdf);
    if ((fl & (kBxdfDiffuse | kBxdfGlossy)) == 0) continue;  // deltas only: nothing to bin
    const bool solid_transmissive = (fl & kBxdfTransmission) != 0 && !mc.material.thin_walled;
    std::vector<float> cosines{1.f, 0.7f, 0.3f, 0.05f, -0.6f};
    if (solid_transmissive) cosines.insert(cosines.end(), {-0.3f, -0.9f});
    const float r = microfacet_roughness(mc.material);
    const float alpha = r * r;
    const bool zoom = r >= 0 && alpha < kZoomAlpha && alpha >= TrowbridgeReitz::kSmoothAlpha;
    for (float c : cosines) {
      Chi2Case base;
      base.name = mc.name + "_" + cos_name(c);
      base.wo = direction(c);
      base.sample = [bxdf](const Vec3f& wo, float uc, const Vec2f& u) {
        return nrlab::sample(bxdf, wo, uc, u, TransportMode::Radiance);
      };
      base.pdf = [bxdf](const Vec3f& wo, const Vec3f& wi) {
        return nrlab::pdf(bxdf, wo, wi, TransportMode::Radiance);
      };
      if (!zoom) {
        cases.push_back(base);
        continue;
      }
      const double scale = 2 * alpha;  // the reflected lobe's angular width
      if (fl & kBxdfReflection) {
        Chi2Case z = base;
        z.name += "_zoom_reflection";
        z.side = Side::Reflection;
        z.zoom = ZoomMap(reflect_z(base.wo), scale);
        cases.push_back(z);
      }
      // Only where wo refracts macroscopically: past the critical angle a narrow lobe
      // transmits almost nothing (a handful of samples, too few for a test of their own).
      const bool refracts =
          mc.material.thin_walled || refract(base.wo, Vec3f(0, 0, 1), mc.material.ior);
      if ((fl & kBxdfTransmission) && refracts) {
        Chi2Case z = base;
        z.name += "_zoom_transmission";
        z.side = Side::Transmission;
        z.zoom = ZoomMap(transmission_center(mc.material, base.wo), scale);
        cases.push_back(z);
      }
    }
  }

  // The visible-normal sampler alone, isotropic and anisotropic, grazing included.
  for (auto [ax, ay, tag] : {std::tuple{0.3f, 0.3f, "iso03"}, std::tuple{0.05f, 0.4f, "aniso"},
                             std::tuple{1.f, 1.f, "iso1"}}) {
    const TrowbridgeReitz d(ax, ay);
    for (float c : {1.f, 0.5f, 0.05f, -0.4f}) {
      Chi2Case vn;
      vn.name = std::string("visible_normals_") + tag + "_" + cos_name(c);
      vn.wo = direction(c, 1.1f);
      vn.sample = [d](const Vec3f& wo, float, const Vec2f& u) -> std::optional<BsdfSample> {
        return BsdfSample{Rgb(1.f), d.sample_wm(wo, u), 1.f, kBxdfGlossy, 1.f};
      };
      vn.pdf = [d](const Vec3f& wo, const Vec3f& wm) { return d.pdf(wo, wm); };
      cases.push_back(vn);
    }
  }
  // An anisotropic rough conductor (materials are isotropic; the distribution is not).
  {
    const ConductorBxdf b(TrowbridgeReitz(0.08f, 0.35f),
                          ConductorFresnel::from_f0(Rgb(0.9f, 0.7f, 0.5f)));
    for (float c : {0.9f, 0.3f}) {
      Chi2Case cc;
      cc.name = "conductor_anisotropic_" + cos_name(c);
      cc.wo = direction(c, 0.9f);
      cc.sample = [b](const Vec3f& wo, float uc, const Vec2f& u) {
        return b.sample(wo, uc, u, TransportMode::Radiance);
      };
      cc.pdf = [b](const Vec3f& wo, const Vec3f& wi) {
        return b.pdf(wo, wi, TransportMode::Radiance);
      };
      cases.push_back(cc);
    }
  }
  return cases;
}

const std::vector<Chi2Case>& cases() {
  static const std::vector<Chi2Case> c = build_cases();
  return c;
}

class BsdfChi2 : public ::testing::TestWithParam<size_t> {};

TEST_P(BsdfChi2, SampleMatchesPdf) {
  const Chi2Case& c = cases()[GetParam()];
  Chi2Options o;
  o.sample_count = kSamples;
  o.seed = 1000 + GetParam();
  o.test_count = static_cast<int>(cases().size());
  o.adaptive_tolerance = kAdaptiveTolerance;
  const Vec3f wo = c.wo;
  int64_t invalid = 0;
  const Chi2Result r = chi2_test_directions(
      [&](Pcg32& rng) -> std::optional<Vec3f> {
        const float uc = rng.next_float();
        const float u0 = rng.next_float();
        const Vec2f u(u0, rng.next_float());
        const auto s = c.sample(wo, uc, u);
        if (!s || s->specular()) return std::nullopt;
        if (!is_valid_value(s->f) || !std::isfinite(s->pdf) || !(s->pdf > 0)) ++invalid;
        if (!on_side(c.side, wo, s->wi)) return std::nullopt;
        return c.zoom.to_zoomed(s->wi);
      },
      [&](const Vec3f& wz) -> double {
        const auto [wi, jac] = c.zoom.from_zoomed(wz);
        if (!on_side(c.side, wo, wi)) return 0.0;
        return static_cast<double>(c.pdf(wo, wi)) * jac;
      },
      o);
  EXPECT_TRUE(r.passed) << c.name << ": " << r.message << " (pdf integral " << r.pdf_integral
                        << ", failed samples " << r.failed_samples << ")";
  EXPECT_EQ(invalid, 0) << c.name << ": samples with invalid f or pdf";
  // The pdf never integrates to more than 1 (beyond the midpoint rule's error).
  EXPECT_LE(r.pdf_integral, 1.0 + 2e-3) << c.name;
}

INSTANTIATE_TEST_SUITE_P(All, BsdfChi2, ::testing::Range<size_t>(0, cases().size()),
                         [](const ::testing::TestParamInfo<size_t>& p) {
                           return cases()[p.param].name;
                         });

}  // namespace
}  // namespace nrlab::testing
