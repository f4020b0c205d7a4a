// Hard inputs for every BxDF and the Bsdf wrapper: wo exactly on the horizon, grazing by
// 1e-4 ... 1e-30, straight up and down; roughness 0, just below and just above the smooth
// threshold, 1; eta = 1 and extreme IORs; exponents 0 and 1e6; black and white colours;
// random numbers at 0 and 1 - 2^-24. Every output must be finite and non-negative, every
// sample a unit vector with a positive pdf, and wo on the horizon scatters nothing.
#include <cmath>

#include "core/bsdf/bsdf.h"
#include "core/sampling/pcg32.h"
#include "core/sampling/warp.h"
#include "tests/core/bsdf/bsdf_test_util.h"
#include "tests/testing/testing.h"

namespace nrlab::testing {
namespace {

std::vector<MaterialCase> extreme_materials() {
  std::vector<MaterialCase> all = all_representative_materials();
  auto add = [&](const std::string& name, MaterialType t, auto&& set) {
    Material m = make_material(t);
    set(m);
    all.push_back({name, m});
  };
  // Roughness 0, below / just above the smooth threshold (alpha = 1e-3 at r = 0.0316), 1.
  for (float r : {0.f, 0.031f, 0.0317f, 0.05f, 1.f}) {
    add(format("conductor_r{}", r), MaterialType::Conductor, [&](Material& m) { m.roughness = r; });
    add(format("schlick_r{}", r), MaterialType::Conductor, [&](Material& m) {
      m.roughness = r;
      m.use_schlick = true;
      m.base_color = Rgb(1.f, 0.f, 0.5f);
    });
    for (float ior : {1.f, 1.0001f, 1.5f, 4.f, 0.25f})
      for (bool thin : {false, true})
        add(format("dielectric_r{}_ior{}_{}", r, ior, thin), MaterialType::Dielectric,
            [&](Material& m) {
              m.roughness = r;
              m.ior = ior;
              m.thin_walled = thin;
            });
    for (float metallic : {0.f, 1.f})
      for (float transmission : {0.f, 1.f})
        add(format("pbr_r{}_m{}_t{}", r, metallic, transmission), MaterialType::Pbr,
            [&](Material& m) {
              m.roughness = r;
              m.metallic = metallic;
              m.transmission = transmission;
              m.base_color = Rgb(0.f, 1.f, 0.5f);
              m.ior = 1.f;
            });
  }
  for (float n : {0.f, 1e6f})
    for (MaterialType t : {MaterialType::Phong, MaterialType::BlinnPhong})
      add(format("{}_n{}", to_string(t), n), t, [&](Material& m) {
        m.exponent = n;
        m.base_color = Rgb(0.3f);
        m.specular = Rgb(0.7f);
      });
  for (MaterialType t : all_material_types())
    add(to_string(t) + "_black", t, [](Material& m) {
      m.base_color = Rgb(0.f);
      m.specular = Rgb(0.f);
    });
  return all;
}

/// Directions on and near the horizon and at the poles, with random azimuths.
std::vector<Vec3f> hard_directions() {
  std::vector<Vec3f> d;
  for (float z : {0.f, 1e-30f, 1e-20f, 1e-8f, 1e-4f, 0.01f, 0.5f, 0.999999f, 1.f})
    for (float sign : {1.f, -1.f})
      for (float phi : {0.f, 4.5f}) {
        const float zz = sign * z;
        const float s = std::sqrt(std::max(0.f, 1 - zz * zz));
        d.emplace_back(s * std::cos(phi), s * std::sin(phi), zz);
      }
  d.emplace_back(0.f, 0.f, 1.f);
  d.emplace_back(0.f, 0.f, -1.f);
  return d;
}

void expect_valid(const Rgb& f, float p, const std::string& what) {
  EXPECT_TRUE(is_valid_value(f)) << what << ": f " << f;
  EXPECT_TRUE(std::isfinite(p) && p >= 0) << what << ": pdf " << p;
}

TEST(HardCases, OutputsAreFiniteAndNonNegative) {
  const std::vector<Vec3f> dirs = hard_directions();
  const std::vector<float> us{0.f, 0.5f, kOneMinusEpsilon};
  for (const MaterialCase& mc : extreme_materials()) {
    const Bxdf b = bxdf_of(mc.material);
    for (TransportMode mode : {TransportMode::Radiance, TransportMode::Importance})
      for (const Vec3f& wo : dirs) {
        // eval and pdf against every other hard direction and the special ones.
        std::vector<Vec3f> wis = dirs;
        wis.push_back(reflect_z(wo));
        wis.push_back(-wo);
        for (const Vec3f& wi : wis) {
          const std::string what = mc.name + " wo " + wo.to_string() + " wi " + wi.to_string();
          expect_valid(eval(b, wo, wi, mode), pdf(b, wo, wi, mode), what);
        }
        // Samples at the corners of the unit square.
        for (float uc : us)
          for (float u0 : us)
            for (float u1 : us) {
              const auto s = sample(b, wo, uc, Vec2f(u0, u1), mode);
              if (!s) continue;
              const std::string what = mc.name + " wo " + wo.to_string();
              expect_valid(s->f, s->pdf, what);
              EXPECT_GT(s->pdf, 0.f) << what;
              EXPECT_NEAR(length(s->wi), 1.f, 1e-4f) << what << " wi " << s->wi;
              EXPECT_TRUE(std::isfinite(s->eta) && s->eta > 0) << what;
            }
      }
  }
}

TEST(HardCases, HorizonScattersNothing) {
  for (const MaterialCase& mc : extreme_materials()) {
    const Bxdf b = bxdf_of(mc.material);
    for (float phi : {0.f, 1.f, 3.f}) {
      const Vec3f wo(std::cos(phi), std::sin(phi), 0.f);
      for (float uc : {0.f, 0.5f, kOneMinusEpsilon})
        EXPECT_FALSE(sample(b, wo, uc, Vec2f(0.3f, 0.6f), TransportMode::Radiance)) << mc.name;
      for (const Vec3f& wi : {Vec3f(0, 0, 1), Vec3f(0, 0, -1), -wo}) {
        expect_near(eval(b, wo, wi, TransportMode::Radiance), Rgb(0.f), 0.f);
        EXPECT_EQ(pdf(b, wo, wi, TransportMode::Radiance), 0.f) << mc.name;
      }
    }
  }
}

TEST(HardCases, RandomDirectionsStayValid) {
  Pcg32 rng(99, 5);
  for (const MaterialCase& mc : extreme_materials()) {
    const Bxdf b = bxdf_of(mc.material);
    for (int i = 0; i < 300; ++i) {
      float u0 = rng.next_float();
      const Vec3f wo = square_to_uniform_sphere(Vec2f(u0, rng.next_float()));
      u0 = rng.next_float();
      const Vec3f wi = square_to_uniform_sphere(Vec2f(u0, rng.next_float()));
      expect_valid(eval(b, wo, wi, TransportMode::Radiance),
                   pdf(b, wo, wi, TransportMode::Radiance), mc.name);
      const float uc = rng.next_float();
      u0 = rng.next_float();
      if (auto s = sample(b, wo, uc, Vec2f(u0, rng.next_float()), TransportMode::Radiance)) {
        expect_valid(s->f, s->pdf, mc.name + " sample");
      }
    }
  }
}

TEST(HardCases, BsdfWithExtremeFrames) {
  // Shading normal 89.9 degrees from the geometric one, directions on both horizons.
  const Vec3f ng(0, 0, 1);
  const float a = radians(89.9f);
  const Frame shading = Frame::from_z(Vec3f(std::sin(a), 0, std::cos(a)));
  // The frame construction's special case: a normal at the pole.
  const Frame pole = Frame::from_z(Vec3f(0, 0, 1));
  for (const MaterialCase& mc : all_representative_materials()) {
    for (const Frame& f : {shading, pole}) {
      const Bsdf bsdf(bxdf_of(mc.material), f, ng);
      for (const Vec3f& wo : hard_directions()) {
        for (const Vec3f& wi : hard_directions()) {
          expect_valid(bsdf.f(wo, wi), bsdf.pdf(wo, wi), mc.name);
        }
        for (float uc : {0.f, 0.5f, kOneMinusEpsilon}) {
          const auto s = bsdf.sample(wo, uc, Vec2f(0.5f, kOneMinusEpsilon));
          if (!s) continue;
          expect_valid(s->f, s->pdf, mc.name);
          EXPECT_GT(s->pdf, 0.f);
        }
      }
    }
  }
}

}  // namespace
}  // namespace nrlab::testing
