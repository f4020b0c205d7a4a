// nrlab-test-labels: unit
// MaterialBxdfs::diffuse_ahead() against the Bsdf it stands for: for untextured Lambertian
// materials without a normal texture, the shading normal, has_non_specular(), eval() and
// sample() to the bit, whatever the normals, directions and draws (flat and smooth shading,
// shading normals that face_forward() flips, both sides, grazing directions, the centre and
// edges of the sample square); every other point is left to the scalar code (made = false).
//
// Compiled with -ffp-contract=off (tests/CMakeLists.txt), as the path tracer that builds the
// reference Bsdf inline is: with contraction the inline frame would round differently here.
#include <bit>
#include <cmath>
#include <vector>

#include "core/accel/hit.h"
#include "core/bsdf/bsdf.h"
#include "core/bsdf/material_bxdfs.h"
#include "core/sampling/pcg32.h"
#include "core/sampling/warp.h"
#include "core/scene/scene.h"
#include "tests/core/bsdf/bsdf_test_util.h"
#include "tests/testing/testing.h"

namespace nrlab::testing {
namespace {

uint32_t bits(float v) {
  return std::bit_cast<uint32_t>(v);
}

void expect_bits(const Vec3f& a, const Vec3f& b, const char* what) {
  for (int c = 0; c < 3; ++c) EXPECT_EQ(bits(a[c]), bits(b[c])) << what << " component " << c;
}

Vec3f random_unit(Pcg32& rng) {
  const float u0 = rng.next_float();
  return square_to_uniform_sphere(Vec2f(u0, rng.next_float()));
}

TEST(MaterialBxdfs, DiffuseAheadIsTheBsdfBitForBit) {
  Scene scene;
  Material diffuse = make_material(MaterialType::Diffuse);
  diffuse.base_color = Rgb(0.5f, 0.6f, 0.7f);
  Material black = make_material(MaterialType::Diffuse);
  black.base_color = Rgb(0.f);
  Material textured = diffuse;
  textured.base_color_texture.texture = 0;
  Material normal_mapped = diffuse;
  normal_mapped.normal_texture.texture = 0;
  Texture t;
  t.name = "grey";
  t.image = std::make_shared<Image>(1, 1, 3, 0.5f);
  scene.textures.push_back(t);
  scene.materials = {diffuse, black, make_material(MaterialType::Conductor), textured,
                     normal_mapped, make_material(MaterialType::Dielectric)};
  const MaterialBxdfs cache(scene);

  Pcg32 rng(17, 3);
  const size_t n = 803;
  std::vector<SurfaceInteraction> si(n);
  std::vector<Vec3f> wi(n);
  std::vector<uint8_t> active(n), has_wi(n);
  std::vector<float> ux(n), uy(n);
  for (size_t i = 0; i < n; ++i) {
    SurfaceInteraction& s = si[i];
    const uint32_t kind = rng.uniform_u32(8);
    s.n = kind == 7 ? Vec3f(0, 0, -1) : random_unit(rng);
    switch (rng.uniform_u32(6)) {
      case 0:
      case 1:
        s.shading_n = s.n;  // flat
        break;
      case 2:
        s.shading_n = normalize(s.n + random_unit(rng) * 0.3f);  // smooth
        break;
      case 3:
        s.shading_n = normalize(-s.n + random_unit(rng) * 0.2f);  // faced forward (flipped)
        break;
      case 4:
        s.shading_n = s.n * 1.5f;  // not unit: the scalar code normalizes it
        break;
      default:
        s.shading_n = normalize(Vec3f(s.n.x, s.n.y, 0.f) + Vec3f(0, 0, 1e-3f));  // far off
        break;
    }
    if (rng.uniform_u32(50) == 0) s.n = Vec3f(std::nanf(""), 0, 1);
    s.material = static_cast<int>(rng.uniform_u32(8)) - 1;  // -1 and 6 are out of the list
    if (rng.uniform_u32(3) != 0) s.material = rng.uniform_u32(2);  // mostly the diffuse ones
    // wo on either side, sometimes grazing the geometric plane.
    s.wo = random_unit(rng);
    if (rng.uniform_u32(10) == 0) s.wo = normalize(s.wo - s.n * dot(s.wo, s.n) + s.n * 1e-7f);
    wi[i] = random_unit(rng);
    has_wi[i] = rng.uniform_u32(4) != 0;
    active[i] = rng.uniform_u32(10) != 0;
    ux[i] = rng.next_float();
    uy[i] = rng.next_float();
    switch (rng.uniform_u32(12)) {
      case 0:
        ux[i] = uy[i] = 0.5f;  // the disk's centre
        break;
      case 1:
        ux[i] = 0.f;
        break;
      case 2:
        uy[i] = 0.99999994f;
        break;
      case 3:
        uy[i] = ux[i];  // the wedges' diagonal
        break;
      default:
        break;
    }
  }
  std::vector<BsdfAhead> out(n);
  for (BsdfAhead& o : out) o.ns = Vec3f(123.f);  // stays on inactive entries
  cache.diffuse_ahead(n, si.data(), active.data(), wi.data(), has_wi.data(), ux.data(), uy.data(),
                      out.data());

  int made = 0, sampled = 0;
  for (size_t i = 0; i < n; ++i) {
    SCOPED_TRACE(format("entry {}: {}, u ({}, {})", i, si[i].to_string(), ux[i], uy[i]));
    const BsdfAhead& o = out[i];
    if (!active[i]) {
      EXPECT_EQ(o.ns, Vec3f(123.f));
      continue;
    }
    const int m = si[i].material;
    if (m != 0 && m != 1) {
      EXPECT_FALSE(o.made);
      continue;
    }
    if (!o.made) continue;  // a normal the scalar code renormalizes, or a NaN
    ++made;
    const Bsdf b = cache.bsdf(si[i]);
    EXPECT_EQ(o.non_specular, b.has_non_specular());
    expect_bits(o.ns, b.shading_frame().n, "shading normal");
    if (has_wi[i]) {
      const Bsdf::Eval e = b.eval(si[i].wo, wi[i]);
      expect_bits(o.eval.f, e.f, "eval f");
      EXPECT_EQ(bits(o.eval.pdf), bits(e.pdf));
    }
    const auto s = b.sample(si[i].wo, 0.5f, {ux[i], uy[i]});
    ASSERT_EQ(o.sample.has_value(), s.has_value());
    if (!s) continue;
    ++sampled;
    expect_bits(o.sample->f, s->f, "sample f");
    expect_bits(o.sample->wi, s->wi, "sample wi");
    EXPECT_EQ(bits(o.sample->pdf), bits(s->pdf));
    EXPECT_EQ(o.sample->flags, s->flags);
    EXPECT_EQ(bits(o.sample->eta), bits(s->eta));
  }
#ifdef __AVX2__
  // Most diffuse points are made by the lanes (the others: non-unit or NaN normals).
  EXPECT_GT(made, 200);
  EXPECT_GT(sampled, 100);
#else
  EXPECT_EQ(made, 0);  // no lanes: the path tracer builds every BSDF itself
#endif
}

}  // namespace
}  // namespace nrlab::testing
