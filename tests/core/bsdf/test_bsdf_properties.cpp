// Deterministic properties of every BxDF: sample() returns exactly eval() and pdf() at the
// sampled direction; reciprocity (generalized, with eta^2, for refraction); energy
// conservation of white materials at all angles (quadrature plus the delta lobes' exact
// weights); no density or value across the surface for reflection-only lobes; the smooth
// dielectric's known reflectance, R + T = 1 and total internal reflection; the normalizations
// of Phong and Blinn-Phong; and the glTF model reducing to its parts.
#include <cmath>

#include "core/bsdf/bsdf.h"
#include "core/sampling/pcg32.h"
#include "core/sampling/warp.h"
#include "tests/core/bsdf/bsdf_test_util.h"
#include "tests/testing/testing.h"

namespace nrlab::testing {
namespace {

/// Every representative material, plus both ends of the roughness range.
std::vector<MaterialCase> property_materials() {
  std::vector<MaterialCase> all = all_representative_materials();
  for (MaterialType t : {MaterialType::Conductor, MaterialType::Dielectric, MaterialType::Pbr})
    for (float r : {0.f, 0.0317f, 1.f}) {
      Material m = make_material(t);
      m.roughness = r;
      if (t == MaterialType::Pbr) m.transmission = 0.5f;
      all.push_back({format("{}_r{}", to_string(t), r), m});
    }
  return all;
}

Vec3f random_direction(Pcg32& rng) {
  const float u0 = rng.next_float();
  return square_to_uniform_sphere(Vec2f(u0, rng.next_float()));
}

TEST(BxdfProperties, SampleReturnsEvalAndPdf) {
  Pcg32 rng(7, 1);
  for (const MaterialCase& mc : property_materials()) {
    const Bxdf b = bxdf_of(mc.material);
    int non_delta = 0;
    for (int i = 0; i < 2000; ++i) {
      const Vec3f wo = random_direction(rng);
      const float uc = rng.next_float(), u0 = rng.next_float();
      const auto s = sample(b, wo, uc, Vec2f(u0, rng.next_float()), TransportMode::Radiance);
      if (!s) continue;
      ASSERT_TRUE(is_valid_value(s->f) && std::isfinite(s->pdf) && s->pdf > 0)
          << mc.name << " wo " << wo << " f " << s->f << " pdf " << s->pdf;
      EXPECT_NEAR(length(s->wi), 1.f, 1e-5f) << mc.name;
      if (s->specular()) continue;
      ++non_delta;
      // The same computation: equal up to the last bit, 4 ulps allowed.
      const Rgb f = eval(b, wo, s->wi, TransportMode::Radiance);
      for (int c = 0; c < 3; ++c) EXPECT_FLOAT_EQ(s->f[c], f[c]) << mc.name << " wo " << wo;
      EXPECT_FLOAT_EQ(s->pdf, pdf(b, wo, s->wi, TransportMode::Radiance)) << mc.name;
      // The sampled lobe's side agrees with its flag.
      EXPECT_EQ(s->transmission(), !same_hemisphere(wo, s->wi)) << mc.name;
    }
    if (flags(b) & (kBxdfDiffuse | kBxdfGlossy)) {
      EXPECT_GT(non_delta, 100) << mc.name;
    }
  }
}

TEST(BxdfProperties, DeltaOnlyBxdfsHaveNoValueOrDensity) {
  for (const MaterialCase& mc : property_materials()) {
    const Bxdf b = bxdf_of(mc.material);
    if (flags(b) & (kBxdfDiffuse | kBxdfGlossy)) continue;
    for (float c : {1.f, 0.5f, 0.1f, -0.4f}) {
      const Vec3f wo = direction(c);
      for (const Vec3f& wi : {reflect_z(wo), -wo, direction(0.3f, 2.f)}) {
        expect_near(eval(b, wo, wi, TransportMode::Radiance), Rgb(0.f), 0.f);
        EXPECT_EQ(pdf(b, wo, wi, TransportMode::Radiance), 0.f) << mc.name;
      }
    }
  }
}

/// The IOR on the side of w for a material (1 outside; the material's inside, unless thin).
float side_ior(const Material& m, const Vec3f& w) {
  const bool transmissive =
      m.type == MaterialType::Dielectric || (m.type == MaterialType::Pbr && m.transmission > 0);
  return (transmissive && !m.thin_walled && w.z < 0) ? m.ior : 1.f;
}

TEST(BxdfProperties, Reciprocity) {
  // f(wo, wi) / eta_o^2 = f(wi, wo) / eta_i^2 in radiance mode (Veach 1997, 5.2); for a
  // reflection both etas are equal. Directions at least 0.05 from the horizon: there both
  // sides evaluate a half vector from nearly opposite vectors and float round-off (1e-7
  // relative) is amplified by up to 1/cos.
  Pcg32 rng(11, 3);
  for (const MaterialCase& mc : property_materials()) {
    const Bxdf b = bxdf_of(mc.material);
    int tested = 0;
    for (int i = 0; i < 3000; ++i) {
      const Vec3f wo = random_direction(rng), wi = random_direction(rng);
      if (std::abs(wo.z) < 0.05f || std::abs(wi.z) < 0.05f) continue;
      const Rgb a = eval(b, wo, wi, TransportMode::Radiance) / sqr(side_ior(mc.material, wo));
      const Rgb r = eval(b, wi, wo, TransportMode::Radiance) / sqr(side_ior(mc.material, wi));
      for (int c = 0; c < 3; ++c) {
        // Relative 1e-3: pow(cos, 300) of Phong turns a 1e-7 difference into 3e-5, microfacet
        // half vectors of refraction differ by a few ulps in direction.
        EXPECT_NEAR(a[c], r[c], 1e-3f * std::max(a[c], r[c]) + 1e-6f)
            << mc.name << " wo " << wo << " wi " << wi;
      }
      tested += max_component(a) > 0;
    }
    if (flags(b) & (kBxdfDiffuse | kBxdfGlossy)) {
      EXPECT_GT(tested, 100) << mc.name;
    }
  }
}

TEST(BxdfProperties, ReflectionOnlyLobesAreZeroAcrossTheSurface) {
  Pcg32 rng(5, 9);
  for (const MaterialCase& mc : property_materials()) {
    const Bxdf b = bxdf_of(mc.material);
    if (flags(b) & kBxdfTransmission) continue;
    for (int i = 0; i < 2000; ++i) {
      const Vec3f wo = random_direction(rng);
      Vec3f wi = random_direction(rng);
      if (same_hemisphere(wo, wi)) wi = flip_z(wi);
      EXPECT_EQ(pdf(b, wo, wi, TransportMode::Radiance), 0.f) << mc.name;
      expect_near(eval(b, wo, wi, TransportMode::Radiance), Rgb(0.f), 0.f);
      // And no sample goes there.
      const float uc = rng.next_float(), u0 = rng.next_float();
      if (auto s = sample(b, wo, uc, Vec2f(u0, rng.next_float()), TransportMode::Radiance)) {
        EXPECT_TRUE(same_hemisphere(wo, s->wi)) << mc.name;
      }
    }
  }
}

/// White versions of every BxDF family (reflectance 1 wherever the model has one).
std::vector<MaterialCase> white_materials() {
  std::vector<MaterialCase> w;
  auto add = [&](const std::string& name, MaterialType t, auto&& set) {
    Material m = make_material(t);
    set(m);
    w.push_back({name, m});
  };
  add("diffuse", MaterialType::Diffuse, [](Material& m) { m.base_color = Rgb(1.f); });
  for (MaterialType t : {MaterialType::Phong, MaterialType::BlinnPhong})
    for (float n : {0.f, 1.f, 4.f, 10.f, 50.f, 500.f})
      for (float ks : {0.5f, 1.f}) {
        add(format("{}_n{}_ks{}", to_string(t), n, ks), t, [&](Material& m) {
          m.base_color = Rgb(1 - ks);
          m.specular = Rgb(ks);
          m.exponent = n;
        });
      }
  for (float r : {0.f, 0.05f, 0.3f, 0.6f, 1.f})
    add(format("conductor_f0_1_r{}", r), MaterialType::Conductor, [&](Material& m) {
      m.use_schlick = true;
      m.base_color = Rgb(1.f);
      m.roughness = r;
    });
  for (float ior : {1.5f, 1 / 1.33f, 2.4f})
    for (float r : {0.f, 0.05f, 0.3f, 1.f})
      for (bool thin : {false, true})
        add(format("dielectric_ior{}_r{}_{}", ior, r, thin ? "thin" : "solid"),
            MaterialType::Dielectric, [&](Material& m) {
              m.ior = ior;
              m.roughness = r;
              m.thin_walled = thin;
              m.base_color = Rgb(1.f);
            });
  add("mirror", MaterialType::Mirror, [](Material& m) { m.base_color = Rgb(1.f); });
  for (float metallic : {0.f, 0.5f, 1.f})
    for (float transmission : {0.f, 0.5f, 1.f})
      for (float r : {0.f, 0.05f, 0.17f, 0.5f, 1.f})
        for (bool thin : {false, true}) {
          if (thin && transmission == 0) continue;
          add(format("pbr_m{}_t{}_r{}_{}", metallic, transmission, r, thin ? "thin" : "solid"),
              MaterialType::Pbr, [&](Material& m) {
                m.base_color = Rgb(1.f);
                m.metallic = metallic;
                m.transmission = transmission;
                m.roughness = r;
                m.thin_walled = thin;
              });
        }
  return w;
}

/// Albedo = integral of the non-delta lobes (adaptive quadrature, error estimate e) + the delta
/// lobes' weights (uc scan, error <= max(weight / probability) / 8192 < 2.5e-4), in Importance
/// mode: radiance-mode refraction scales by 1/eta^2, which is not energy. kSlack covers the
/// Pbr diffuse coupling, whose Schlick average table is interpolated (up to 4e-3 low in S,
/// core/bsdf/schlick_average.h); the specular layer's masking loss absorbs it in practice:
/// the largest albedo measured over all these cases is 1 + 1.1e-4.
void expect_energy_conserved(const std::string& family) {
  constexpr double kDeltaError = 2.5e-4, kSlack = 1e-3;
  int tested = 0;
  for (const MaterialCase& mc : white_materials()) {
    if (mc.name.rfind(family, 0) != 0) continue;
    ++tested;
    const Bxdf b = bxdf_of(mc.material);
    for (float c : {1.f, 0.7f, 0.3f, 0.1f, 0.02f, -0.5f, -0.9f}) {
      const Vec3f wo = direction(c);
      const Quadrature q = non_delta_albedo(b, wo, TransportMode::Importance, 0, 1e-4);
      const double delta =
          (flags(b) & kBxdfSpecular) ? delta_albedo(b, wo, TransportMode::Importance).x : 0.0;
      EXPECT_LE(q.value + delta, 1 + q.error + kDeltaError + kSlack)
          << mc.name << " cos " << c << ": quadrature " << q.value << " +- " << q.error
          << ", delta " << delta;
    }
  }
  EXPECT_GT(tested, 0) << family;
}

class WhiteMaterialsConserveEnergy : public ::testing::TestWithParam<std::string> {};

TEST_P(WhiteMaterialsConserveEnergy, AlbedoAtMostOne) {
  expect_energy_conserved(GetParam());
}

// Every family of white_materials(), one test each (ctest runs them in parallel).
INSTANTIATE_TEST_SUITE_P(Families, WhiteMaterialsConserveEnergy,
                         ::testing::Values("diffuse", "phong", "blinn_phong", "conductor",
                                           "dielectric", "mirror", "pbr_m0_", "pbr_m0.5_",
                                           "pbr_m1_"),
                         [](const ::testing::TestParamInfo<std::string>& p) {
                           std::string n = p.param;
                           for (char& ch : n)
                             if (ch == '.') ch = 'p';
                           if (n.back() == '_') n.pop_back();
                           return n;
                         });

TEST(BxdfProperties, WhiteMaterialFamiliesAreAllTested) {
  // Every white material belongs to one of the families above.
  const std::vector<std::string> families{"diffuse",   "phong",      "blinn_phong",
                                          "conductor", "dielectric", "mirror",
                                          "pbr_m0_",   "pbr_m0.5_",  "pbr_m1_"};
  for (const MaterialCase& mc : white_materials()) {
    bool found = false;
    for (const std::string& f : families) found = found || mc.name.rfind(f, 0) == 0;
    EXPECT_TRUE(found) << mc.name;
  }
}

TEST(BxdfProperties, LosslessMaterialsReflectEverything) {
  // Materials without masking losses: a white Lambertian and mirror, smooth dielectrics
  // (R + T = 1 in Importance mode), solid or thin, from both sides.
  for (const MaterialCase& mc : white_materials()) {
    const Material& m = mc.material;
    const bool lossless = m.type == MaterialType::Diffuse || m.type == MaterialType::Mirror ||
                          (m.type == MaterialType::Dielectric && m.roughness == 0);
    if (!lossless) continue;
    const Bxdf b = bxdf_of(m);
    for (float c : {1.f, 0.7f, 0.3f, 0.05f, -0.3f, -0.8f}) {
      const Quadrature q = non_delta_albedo(b, direction(c), TransportMode::Importance, 0, 1e-6);
      const double delta = delta_albedo(b, direction(c), TransportMode::Importance).x;
      EXPECT_NEAR(q.value + delta, 1.0, q.error + 2.5e-4 + 1e-5) << mc.name << " cos " << c;
    }
  }
}

TEST(Dielectric, SmoothNormalIncidence) {
  for (float eta : {1.33f, 1.5f, 2.4f, 1 / 1.5f}) {
    const DielectricBxdf d(eta, TrowbridgeReitz::from_roughness(0));
    const float r = sqr((eta - 1) / (eta + 1));
    for (float side : {1.f, -1.f}) {
      const Vec3f wo(0, 0, side);
      // uc = 0 picks reflection (probability R), uc -> 1 transmission (probability 1 - R).
      const auto sr = d.sample(wo, 0.f, Vec2f(0.5f), TransportMode::Importance);
      const auto st = d.sample(wo, kOneMinusEpsilon, Vec2f(0.5f), TransportMode::Importance);
      const auto st_rad = d.sample(wo, kOneMinusEpsilon, Vec2f(0.5f), TransportMode::Radiance);
      ASSERT_TRUE(sr && st && st_rad);
      EXPECT_TRUE(sr->specular() && !sr->transmission());
      EXPECT_TRUE(st->specular() && st->transmission());
      EXPECT_NEAR(sr->pdf, r, 1e-6f) << eta;
      EXPECT_NEAR(sr->f.x * std::abs(sr->wi.z), r, 1e-6f) << eta;
      EXPECT_NEAR(st->pdf, 1 - r, 1e-6f) << eta;
      EXPECT_NEAR(st->f.x * std::abs(st->wi.z) + sr->f.x * std::abs(sr->wi.z), 1.f, 1e-6f);
      expect_near(st->wi, -wo, 1e-6f);
      // Radiance: the transmitted radiance is scaled by (n_o / n_i)^2 = 1 / etap^2.
      const float etap = side > 0 ? eta : 1 / eta;
      EXPECT_NEAR(st_rad->eta, etap, 1e-6f);
      EXPECT_NEAR(st_rad->f.x * std::abs(st_rad->wi.z), (1 - r) / sqr(etap), 1e-6f) << eta;
    }
  }
}

TEST(Dielectric, TotalInternalReflection) {
  const float eta = 1.5f, critical = std::sqrt(1 - 1 / sqr(eta));
  const DielectricBxdf d(eta, TrowbridgeReitz::from_roughness(0));
  for (float c : {critical - 1e-3f, 0.5f, 0.1f, 0.01f}) {
    const Vec3f wo = direction(-c);  // inside, beyond the critical angle
    EXPECT_EQ(fresnel_dielectric(wo.z, eta), 1.f);
    for (float uc : {0.f, 0.5f, kOneMinusEpsilon}) {
      const auto s = d.sample(wo, uc, Vec2f(0.3f), TransportMode::Radiance);
      ASSERT_TRUE(s);
      EXPECT_FALSE(s->transmission()) << c;
      EXPECT_NEAR(s->f.x * std::abs(s->wi.z) / s->pdf, 1.f, 1e-6f);
      expect_near(s->wi, reflect_z(wo), 0.f);
    }
  }
  // Just inside the critical angle light gets out.
  const auto s = d.sample(direction(-(critical + 1e-2f)), kOneMinusEpsilon, Vec2f(0.3f),
                          TransportMode::Radiance);
  ASSERT_TRUE(s);
  EXPECT_TRUE(s->transmission());
}

TEST(PhongFamily, SpecularAlbedoIsKsAtNormalIncidence) {
  // The normalizations make the specular lobe's albedo exactly ks for wo = n.
  for (float n : {0.f, 1.f, 10.f, 100.f, 1000.f}) {
    const PhongBxdf phong(Rgb(0.f), Rgb(1.f), n);
    const BlinnPhongBxdf blinn(Rgb(0.f), Rgb(1.f), n);
    for (const Bxdf& b : {Bxdf(phong), Bxdf(blinn)}) {
      const Quadrature q = non_delta_albedo(b, Vec3f(0, 0, 1), TransportMode::Radiance, 0, 1e-6);
      EXPECT_NEAR(q.value, 1.0, q.error + 1e-5) << to_string(b);
    }
  }
}

TEST(Pbr, ReducesToItsParts) {
  const Rgb c(0.9f, 0.5f, 0.2f);
  Pcg32 rng(3, 3);
  for (float r : {0.1f, 0.4f, 1.f}) {
    // Metallic 1: a Schlick conductor with F0 = base colour.
    const PbrBxdf metal(PbrParams{c, 1.f, r, 0.f, 1.5f, false});
    const ConductorBxdf conductor(TrowbridgeReitz::from_roughness(r), ConductorFresnel::from_f0(c));
    // Transmission 1, metallic 0: the dielectric tinted by the base colour.
    for (bool thin : {false, true}) {
      const PbrBxdf glass(PbrParams{c, 0.f, r, 1.f, 1.45f, thin});
      const DielectricBxdf dielectric(1.45f, TrowbridgeReitz::from_roughness(r), c, thin);
      for (int i = 0; i < 500; ++i) {
        const Vec3f wo = random_direction(rng), wi = random_direction(rng);
        for (auto mode : {TransportMode::Radiance, TransportMode::Importance}) {
          expect_near(glass.eval(wo, wi, mode), dielectric.eval(wo, wi, mode), 1e-6f);
          EXPECT_NEAR(glass.pdf(wo, wi, mode), dielectric.pdf(wo, wi, mode),
                      1e-6f * dielectric.pdf(wo, wi, mode));
          expect_near(metal.eval(wo, wi, mode), conductor.eval(wo, wi, mode), 1e-6f);
          EXPECT_NEAR(metal.pdf(wo, wi, mode), conductor.pdf(wo, wi, mode),
                      1e-6f * conductor.pdf(wo, wi, mode));
        }
      }
    }
  }
}

TEST(Pbr, DielectricF0FollowsIor) {
  // Smooth opaque dielectric Pbr: the delta reflection at normal incidence is
  // ((ior - 1) / (ior + 1))^2 (0.04 for glTF's default 1.5).
  for (float ior : {1.5f, 1.8f}) {
    const PbrBxdf p(PbrParams{Rgb(0.5f), 0.f, 0.f, 0.f, ior, false});
    const Rgb d = delta_albedo(Bxdf(p), Vec3f(0, 0, 1), TransportMode::Radiance);
    EXPECT_NEAR(d.x, sqr((ior - 1) / (ior + 1)), 2.5e-4f);
  }
}

}  // namespace
}  // namespace nrlab::testing
