// The world-space Bsdf: the geometric normal decides reflection and transmission whatever the
// shading normal says (no light through an opaque surface, no negative values), samples agree
// with f() and pdf(), textures are looked up at the surface point, normal maps tilt the
// shading frame the way glTF specifies, and bad inputs fall back to safe frames.
#include <array>
#include <cmath>
#include <memory>

#include "core/accel/hit.h"
#include "core/bsdf/bsdf.h"
#include "core/bsdf/material_bxdfs.h"
#include "core/bsdf/normal_map.h"
#include "core/sampling/pcg32.h"
#include "core/sampling/warp.h"
#include "tests/core/bsdf/bsdf_test_util.h"
#include "tests/testing/testing.h"

namespace nrlab::testing {
namespace {

Vec3f random_direction(Pcg32& rng) {
  const float u0 = rng.next_float();
  return square_to_uniform_sphere(Vec2f(u0, rng.next_float()));
}

/// A shading frame tilted by `degrees` from the geometric normal ng = +z, about the y axis.
Frame tilted_frame(float degrees) {
  const float a = radians(degrees);
  return Frame::from_z(Vec3f(std::sin(a), 0, std::cos(a)));
}

TEST(Bsdf, GeometricNormalDecidesReflectionAndTransmission) {
  const Vec3f ng(0, 0, 1);
  Pcg32 rng(17, 2);
  for (const MaterialCase& mc : all_representative_materials()) {
    for (float tilt : {30.f, 70.f, 89.f}) {
      const Bsdf bsdf(bxdf_of(mc.material), tilted_frame(tilt), ng);
      const bool reflective_only = (bsdf.flags() & kBxdfTransmission) == 0;
      for (int i = 0; i < 1000; ++i) {
        const Vec3f wo = random_direction(rng), wi = random_direction(rng);
        const bool geometric_reflection = dot(wo, ng) * dot(wi, ng) > 0;
        const Rgb f = bsdf.f(wo, wi);
        const float p = bsdf.pdf(wo, wi);
        ASSERT_TRUE(is_valid_value(f)) << mc.name;
        ASSERT_TRUE(std::isfinite(p) && p >= 0) << mc.name;
        if (reflective_only && !geometric_reflection) {
          // Light never passes through the geometric surface of an opaque material.
          EXPECT_EQ(max_component(f), 0.f) << mc.name << " tilt " << tilt;
          EXPECT_EQ(p, 0.f) << mc.name;
        }
        // Either both normals agree on the kind of event or nothing happens.
        const Vec3f wo_l = bsdf.shading_frame().to_local(wo);
        const Vec3f wi_l = bsdf.shading_frame().to_local(wi);
        if (geometric_reflection != same_hemisphere(wo_l, wi_l)) {
          EXPECT_EQ(max_component(f), 0.f) << mc.name;
          EXPECT_EQ(p, 0.f) << mc.name;
        }
        // Samples obey the same rule.
        const float uc = rng.next_float(), u0 = rng.next_float();
        if (auto s = bsdf.sample(wo, uc, Vec2f(u0, rng.next_float()))) {
          const bool sampled_reflection = dot(wo, ng) * dot(s->wi, ng) > 0;
          EXPECT_EQ(sampled_reflection, !s->transmission()) << mc.name;
          if (reflective_only) {
            EXPECT_TRUE(sampled_reflection) << mc.name;
          }
          EXPECT_TRUE(is_valid_value(s->f) && s->pdf > 0 && std::isfinite(s->pdf)) << mc.name;
          EXPECT_GT(max_component(s->f), 0.f) << mc.name;
        }
      }
    }
  }
}

TEST(Bsdf, SamplesAgreeWithFAndPdf) {
  Pcg32 rng(23, 4);
  const Vec3f ng = normalize(Vec3f(0.2f, -0.3f, 1.f));
  const Frame shading = Frame::from_z(normalize(ng + Vec3f(0.3f, 0.1f, 0.f)));
  for (const MaterialCase& mc : all_representative_materials()) {
    const Bsdf bsdf(bxdf_of(mc.material), shading, ng);
    // World -> local -> world round-trips move wi by ~3e-7 rad; a lobe of width alpha changes
    // by up to ~16 / alpha per radian there (1e-3 relative for alpha = 0.0025, 0.05 for Phong's
    // n = 300 lobe is far less): 1e-2 for the sharp lobes, 1e-3 for the rest.
    const float r = microfacet_roughness(mc.material);
    const float tol = r >= 0 && r * r < 0.02f ? 1e-2f : 1e-3f;
    for (int i = 0; i < 2000; ++i) {
      const Vec3f wo = random_direction(rng);
      const float uc = rng.next_float(), u0 = rng.next_float();
      const auto s = bsdf.sample(wo, uc, Vec2f(u0, rng.next_float()));
      if (!s || s->specular()) continue;
      const Rgb f = bsdf.f(wo, s->wi);
      const float p = bsdf.pdf(wo, s->wi);
      for (int c = 0; c < 3; ++c)
        EXPECT_NEAR(f[c], s->f[c], tol * s->f[c] + 1e-6f) << mc.name << " wo " << wo;
      EXPECT_NEAR(p, s->pdf, tol * s->pdf + 1e-6f) << mc.name;
    }
  }
}

TEST(Bsdf, MatchesTheBxdfWhenNormalsAgree) {
  Pcg32 rng(29, 1);
  const Frame shading = Frame::from_z(normalize(Vec3f(0.4f, 0.2f, 0.9f)));
  for (const MaterialCase& mc : all_representative_materials()) {
    const Bxdf b = bxdf_of(mc.material);
    const Bsdf bsdf(b, shading, shading.n);
    for (int i = 0; i < 200; ++i) {
      const Vec3f wo = random_direction(rng), wi = random_direction(rng);
      const Rgb expected =
          eval(b, shading.to_local(wo), shading.to_local(wi), TransportMode::Radiance);
      expect_near(bsdf.f(wo, wi), expected, 1e-6f);
    }
    EXPECT_EQ(bsdf.flags(), flags(b));
    EXPECT_NE(bsdf.to_string().find("Bsdf("), std::string::npos);
  }
}

/// A scene with one unit quad in the xy-plane (geometric normal +z) whose glTF-convention UVs
/// run u along +x and v along -y (image top at +y), and one material.
Scene quad_scene(const Material& m, bool mirror_u = false) {
  Scene s;
  Mesh mesh;
  mesh.positions = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}};
  mesh.uvs = {{0, 1}, {1, 1}, {1, 0}, {0, 0}};
  if (mirror_u)
    for (Vec2f& uv : mesh.uvs) uv.x = 1 - uv.x;
  mesh.triangles = {{0, 1, 2}, {0, 2, 3}};
  mesh.material = 0;
  s.meshes.push_back(mesh);
  Instance inst;
  inst.mesh = 0;
  s.instances.push_back(inst);
  s.materials.push_back(m);
  return s;
}

int add_texture(Scene& s, int w, int h, const std::vector<Rgb>& texels) {
  auto img = std::make_shared<Image>(w, h, 3);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      for (int c = 0; c < 3; ++c) img->at(x, y, c) = texels[static_cast<size_t>(y * w + x)][c];
  Texture t;
  t.name = "t";
  t.image = img;
  t.filter = TextureFilter::Nearest;
  s.textures.push_back(t);
  return static_cast<int>(s.textures.size()) - 1;
}

SurfaceInteraction quad_hit(const Vec2f& uv) {
  SurfaceInteraction si;
  si.p = Vec3f(0.3f, 0.6f, 0.f);
  si.n = si.shading_n = Vec3f(0, 0, 1);
  si.uv = uv;
  si.wo = Vec3f(0, 0, 1);
  si.material = 0;
  return si;
}

TEST(Bsdf, UsesBaseColourTexture) {
  Material m = make_material(MaterialType::Diffuse);
  m.base_color = Rgb(0.5f);
  Scene s = quad_scene(m);
  m.base_color_texture.texture =
      add_texture(s, 2, 1, {Rgb(0.2f, 0.4f, 0.6f), Rgb(0.9f, 0.1f, 0.5f)});
  s.materials[0] = m;
  const Vec3f z(0, 0, 1);
  expect_near(Bsdf(s, quad_hit({0.25f, 0.5f})).f(z, z), Rgb(0.1f, 0.2f, 0.3f) * kInvPi, 1e-6f);
  expect_near(Bsdf(s, quad_hit({0.75f, 0.5f})).f(z, z), Rgb(0.45f, 0.05f, 0.25f) * kInvPi, 1e-6f);
}

/// f of a Bsdf at a fixed pair of directions (for comparing materials).
Rgb f_at(const Bsdf& b) {
  return b.f(normalize(Vec3f(0.3f, 0.1f, 0.9f)), normalize(Vec3f(-0.2f, 0.05f, 0.8f)));
}

TEST(Bsdf, UsesRoughnessMetallicAndTransmissionTextures) {
  const Scene empty;
  const SurfaceInteraction si = quad_hit({0.5f, 0.5f});
  const Frame frame;
  // Conductor roughness from channel 1 (glTF's green), times the factor.
  {
    Material m = make_material(MaterialType::Conductor);
    m.roughness = 0.8f;
    Scene s = quad_scene(m);
    s.materials[0].roughness_texture.texture = add_texture(s, 1, 1, {Rgb(0.9f, 0.5f, 0.1f)});
    s.materials[0].roughness_texture.channel = 1;
    Material plain = m;
    plain.roughness = 0.4f;
    expect_near(f_at(Bsdf(s, si)), f_at(Bsdf(bxdf_of(plain), frame, frame.n)), 1e-6f);
  }
  // Pbr metallic from channel 2 (blue), transmission from channel 0.
  {
    Material m = make_material(MaterialType::Pbr);
    m.metallic = 1;
    m.transmission = 1;
    m.roughness = 0.3f;
    Scene s = quad_scene(m);
    const int t = add_texture(s, 1, 1, {Rgb(0.25f, 0.5f, 0.75f)});
    s.materials[0].metallic_texture = {t, 2, 0, Matrix3::identity()};
    s.materials[0].transmission_texture = {t, 0, 0, Matrix3::identity()};
    Material plain = m;
    plain.metallic = 0.75f;
    plain.transmission = 0.25f;
    expect_near(f_at(Bsdf(s, si)), f_at(Bsdf(bxdf_of(plain), frame, frame.n)), 1e-6f);
  }
  // A material index outside the scene: the default grey diffuse.
  SurfaceInteraction bad = si;
  bad.material = 7;
  expect_near(Bsdf(empty, bad).f(Vec3f(0, 0, 1), Vec3f(0, 0, 1)), Rgb(0.8f) * kInvPi, 1e-6f);
}

TEST(Bsdf, OutOfRangeTexelsAreClamped) {
  Material m = make_material(MaterialType::Pbr);
  m.metallic = 1;
  Scene s = quad_scene(m);
  const int t = add_texture(s, 1, 1, {Rgb(-1.f, 7.f, std::nanf(""))});
  s.materials[0].base_color_texture.texture = t;
  s.materials[0].metallic_texture = {t, 1, 0, Matrix3::identity()};   // 7 -> 1
  s.materials[0].roughness_texture = {t, 2, 0, Matrix3::identity()};  // NaN -> 0
  const Bsdf b(s, quad_hit({0.5f, 0.5f}));
  const auto& p = std::get<PbrBxdf>(b.bxdf()).params();
  EXPECT_EQ(p.metallic, 1.f);
  EXPECT_EQ(p.roughness, 0.f);
  EXPECT_EQ(p.base_color.x, 0.f);
  EXPECT_EQ(p.base_color.z, 0.f);
  Pcg32 rng(1, 1);
  for (int i = 0; i < 100; ++i) {
    const Vec3f wo = random_direction(rng), wi = random_direction(rng);
    EXPECT_TRUE(is_valid_value(b.f(wo, wi)));
  }
}

/// The texel that encodes tangent-space normal n (glTF: n = 2 texel - 1).
Rgb encode_normal(const Vec3f& n) {
  return (n + Vec3f(1.f)) * 0.5f;
}

/// The shading normal of the quad scene with a constant normal map.
Vec3f mapped_normal(const Vec3f& n_tangent, float scale = 1, bool mirror_u = false,
                    const Transform& world_from_object = Transform()) {
  Material m = make_material(MaterialType::Diffuse);
  Scene s = quad_scene(m, mirror_u);
  s.instances[0].world_from_object = world_from_object;
  s.materials[0].normal_texture.texture = add_texture(s, 1, 1, {encode_normal(n_tangent)});
  s.materials[0].normal_scale = scale;
  SurfaceInteraction si = quad_hit({0.4f, 0.3f});
  si.n = si.shading_n = normalize(world_from_object.normal(Vec3f(0, 0, 1)));
  return Bsdf(s, si).shading_frame().n;
}

TEST(NormalMap, FollowsGltfTangentSpace) {
  const float s = 0.5f, c = std::sqrt(0.75f);
  // Flat: the shading normal.
  expect_near(mapped_normal({0, 0, 1}), {0, 0, 1}, 1e-2f);
  // +x is the direction of increasing u, +y is "up" in the image (decreasing v: +y here).
  expect_near(mapped_normal({s, 0, c}), {s, 0, c}, 1e-2f);
  expect_near(mapped_normal({0, s, c}), {0, s, c}, 1e-2f);
  // normal_scale multiplies x and y before normalization.
  expect_near(mapped_normal({s, 0, c}, 2.f), normalize(Vec3f(2 * s, 0, c)), 1e-2f);
  // Mirrored UVs: the tangent follows u, the image's up stays up.
  expect_near(mapped_normal({s, 0, c}, 1, true), {-s, 0, c}, 1e-2f);
  expect_near(mapped_normal({0, s, c}, 1, true), {0, s, c}, 1e-2f);
  // The instance transform carries the frame into world space.
  const Transform rot = Transform::rotate(90, Vec3f(0, 0, 1));
  expect_near(mapped_normal({s, 0, c}, 1, false, rot), {0, s, c}, 1e-2f);
}

TEST(NormalMap, DegenerateInputsKeepTheShadingNormal) {
  // A UV triangle of zero area has no tangent frame.
  EXPECT_FALSE(uv_derivatives({Vec3f(0, 0, 0), Vec3f(1, 0, 0), Vec3f(0, 1, 0)},
                              {Vec2f(0.5f, 0.5f), Vec2f(0.5f, 0.5f), Vec2f(0.5f, 0.5f)}));
  const UvDerivatives d{Vec3f(1, 0, 0), Vec3f(0, -1, 0)};
  // dp/du along the normal: no tangent.
  EXPECT_FALSE(perturb_normal(Vec3f(1, 0, 0), Vec3f(1, 0, 0), d, Vec3f(0, 0, 1)));
  // A mapped normal below the geometric surface is refused.
  EXPECT_FALSE(perturb_normal(Vec3f(0, 0, 1), Vec3f(0, 0, 1), d, Vec3f(1, 0, -0.2f)));
  // A zero texel vector.
  EXPECT_FALSE(perturb_normal(Vec3f(0, 0, 1), Vec3f(0, 0, 1), d, Vec3f(0.f)));
  // A mesh without UVs: no normal mapping.
  Material m = make_material(MaterialType::Diffuse);
  Scene s = quad_scene(m);
  s.meshes[0].uvs.clear();
  s.materials[0].normal_texture.texture = add_texture(s, 1, 1, {encode_normal({0.5f, 0, 0.8f})});
  expect_near(Bsdf(s, quad_hit({0.4f, 0.3f})).shading_frame().n, {0, 0, 1}, 1e-6f);
}

TEST(Bsdf, BadNormalsFallBack) {
  const Scene empty;
  SurfaceInteraction si = quad_hit({0.5f, 0.5f});
  si.material = -1;
  si.shading_n = Vec3f(std::nanf(""), 0, 1);
  expect_near(Bsdf(empty, si).shading_frame().n, si.n, 0.f);
  si.shading_n = Vec3f(0.f);
  expect_near(Bsdf(empty, si).shading_frame().n, si.n, 0.f);
  si.n = Vec3f(0.f);
  si.shading_n = Vec3f(0.f);
  const Bsdf b(empty, si);
  expect_near(b.geometric_normal(), {0, 0, 1}, 0.f);
  // A shading normal opposite the geometric one is flipped into its hemisphere.
  si.n = Vec3f(0, 0, 1);
  si.shading_n = normalize(Vec3f(0.1f, 0, -1));
  EXPECT_GT(Bsdf(empty, si).shading_frame().n.z, 0.f);
}

/// Bit patterns of an Rgb (EXPECT_EQ on floats would accept -0 == +0).
std::array<uint32_t, 3> bits(const Rgb& c) {
  return {float_to_bits(c.x), float_to_bits(c.y), float_to_bits(c.z)};
}

TEST(MaterialBxdfs, BuildsTheSameBsdfsAsTheSceneBitForBit) {
  // Every representative material, plus a textured one (not cached) and a bad index (the
  // default material); flat and smooth shading normals.
  Scene s = quad_scene(make_material(MaterialType::Diffuse));
  s.materials.clear();
  for (const MaterialCase& mc : all_representative_materials()) s.materials.push_back(mc.material);
  Material textured = make_material(MaterialType::Diffuse);
  textured.base_color_texture.texture = add_texture(s, 2, 1, {Rgb(0.2f), Rgb(0.9f, 0.1f, 0.5f)});
  s.materials.push_back(textured);
  const MaterialBxdfs cache(s);
  EXPECT_EQ(cache.constant_count(), s.materials.size() - 1);
  Pcg32 rng(3, 9);
  for (int m = -1; m <= static_cast<int>(s.materials.size()); ++m) {
    for (bool smooth : {false, true}) {
      SurfaceInteraction si = quad_hit({rng.next_float(), rng.next_float()});
      si.material = m;
      if (smooth) si.shading_n = normalize(Vec3f(0.2f, -0.1f, 1.f));
      const Bsdf a(s, si), b = cache.bsdf(si);
      EXPECT_EQ(a.to_string(), b.to_string());
      for (int i = 0; i < 200; ++i) {
        const Vec3f wo = random_direction(rng), wi = random_direction(rng);
        ASSERT_EQ(bits(a.f(wo, wi)), bits(b.f(wo, wi))) << m;
        ASSERT_EQ(float_to_bits(a.pdf(wo, wi)), float_to_bits(b.pdf(wo, wi))) << m;
        // The fused evaluation gives f() and pdf() exactly.
        const Bsdf::Eval e = b.eval(wo, wi);
        ASSERT_EQ(bits(e.f), bits(a.f(wo, wi))) << m;
        ASSERT_EQ(float_to_bits(e.pdf), float_to_bits(a.pdf(wo, wi))) << m;
        const float uc = rng.next_float(), u0 = rng.next_float(), u1 = rng.next_float();
        const auto sa = a.sample(wo, uc, {u0, u1}), sb = b.sample(wo, uc, {u0, u1});
        ASSERT_EQ(sa.has_value(), sb.has_value()) << m;
        if (sa) {
          ASSERT_EQ(bits(sa->f), bits(sb->f)) << m;
          ASSERT_EQ(bits(sa->wi), bits(sb->wi)) << m;
          ASSERT_EQ(float_to_bits(sa->pdf), float_to_bits(sb->pdf)) << m;
        }
      }
    }
  }
}

}  // namespace
}  // namespace nrlab::testing
