// nrlab-test-labels: unit
// Tests for the OBJ + MTL loader and writer: statements, indices, groups, material types,
// textures, errors with file and line, and a write-then-load round trip.
#include <OpenImageIO/imageio.h>

#include "core/base/error.h"
#include "core/base/log.h"
#include "core/image/color.h"
#include "core/scene/obj_loader.h"
#include "core/scene/obj_writer.h"
#include "tests/testing/testing.h"

namespace nrlab {
namespace {

using testing::ScratchDir;

using testing::LogCapture;

using testing::expect_near;

const Mesh& mesh_named(const Scene& s, const std::string& name) {
  for (const Mesh& m : s.meshes)
    if (m.name == name) return m;
  ADD_FAILURE() << "no mesh " << name;
  return s.meshes.at(0);
}

const Material& material_named(const Scene& s, const std::string& name) {
  int i = s.find_material(name);
  EXPECT_GE(i, 0) << name;
  return s.materials.at(static_cast<size_t>(std::max(i, 0)));
}

TEST(Obj, FacesIndicesGroupsAndMissingAttributes) {
  ScratchDir dir;
  dir.write("mats.mtl", "newmtl red\nKd 1 0 0\nnewmtl white\nKd 1 1 1\n");
  fs::path file = dir.write("box.obj", R"(# a quad, a triangle by negative indices, a bare triangle
mtllib mats.mtl
o box
v 0 0 0
v 1 0 0
v 1 1 0
v 0 1 0
vt 0 0
vt 1 0
vt 1 1
vt 0 1
vn 0 0 2
usemtl red
f 1/1/1 2/2/1 3/3/1 4/4/1
g second
f -4//1 -3//1 -2//1
usemtl white
f 1 3 4
s 1
l 1 2
l 2 3
)");
  LogCapture log;
  Scene scene = load_obj(file);
  ASSERT_EQ(scene.meshes.size(), 3u);
  ASSERT_EQ(scene.instances.size(), 3u);
  const Mesh& quad = mesh_named(scene, "box/red");
  EXPECT_EQ(quad.triangles, (std::vector<Vec3u>{{0, 1, 2}, {0, 2, 3}}));  // fan
  ASSERT_EQ(quad.uvs.size(), 4u);
  EXPECT_EQ(quad.uvs[0], Vec2f(0, 1));  // OBJ's bottom-left origin flipped to top-left
  EXPECT_EQ(quad.uvs[2], Vec2f(1, 0));
  expect_near(quad.normals[3], {0, 0, 1});  // normalized
  const Mesh& neg = mesh_named(scene, "box/second/red");
  ASSERT_EQ(neg.positions.size(), 3u);
  expect_near(neg.positions[0], {0, 0, 0});
  expect_near(neg.positions[2], {1, 1, 0});
  EXPECT_TRUE(neg.uvs.empty());
  EXPECT_EQ(neg.normals.size(), 3u);
  const Mesh& bare = mesh_named(scene, "box/second/white");
  EXPECT_TRUE(bare.normals.empty());  // flat shading
  EXPECT_TRUE(bare.uvs.empty());
  EXPECT_EQ(scene.materials.at(static_cast<size_t>(bare.material)).name, "white");
  EXPECT_EQ(log.count("OBJ statement 'l' is not supported"), 1u);
  EXPECT_EQ(log.count("box.obj:20"), 1u);
}

TEST(Obj, MixedAndSmoothNormals) {
  ScratchDir dir;
  fs::path file = dir.write("mixed.obj",
                            "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nvn 0 0 1\n"
                            "f 1//1 2//1 3//1\nf 1 4 2\n");
  Scene scene = load_obj(file);
  const Mesh& m = scene.meshes.at(0);
  ASSERT_EQ(m.normals.size(), m.positions.size());
  for (const Vec3f& n : m.normals) EXPECT_NEAR(length(n), 1.f, 1e-6f);
  ObjOptions smooth;
  smooth.smooth_missing_normals = true;
  fs::path bare = dir.write("bare.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
  EXPECT_TRUE(load_obj(bare).meshes.at(0).normals.empty());
  expect_near(load_obj(bare, smooth).meshes.at(0).normals.at(1), {0, 0, 1});
}

TEST(Obj, MtlMaterialTypesAndTexture) {
  ScratchDir dir;
  {
    auto out = OIIO::ImageOutput::create((dir / "tex file.png").string());
    ASSERT_TRUE(out);
    OIIO::ImageSpec spec(1, 1, 3, OIIO::TypeDesc::UINT8);
    const uint8_t px[3] = {128, 64, 255};
    ASSERT_TRUE(out->open((dir / "tex file.png").string(), spec));
    ASSERT_TRUE(out->write_image(OIIO::TypeDesc::UINT8, px));
    out->close();
  }
  dir.write("m.mtl", R"(# every mapping of obj_loader.h
newmtl red
Kd 1 0 0
Ka 0.1 0.1 0.1
newmtl shiny
Kd 0.5 0.5 0.5
Ks 0.3 0.3 0.3
Ns 50
illum 2
newmtl mirror
Kd 0 0 0
Ks 0.9 0.9 0.9
illum 3
newmtl glass
Ni 1.33
illum 7
newmtl lamp
Kd 0 0 0
Ke 5 4 3
newmtl faded
Kd 0.2 0.2 0.2
d 0.25
newmtl textured
Kd 1 1 1
map_Kd -s 1 1 1 tex file.png
)");
  std::string obj = "mtllib m.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\n";
  for (const char* m : {"red", "shiny", "mirror", "glass", "lamp", "faded", "textured"})
    obj += std::string("usemtl ") + m + "\nf 1 2 3\n";
  LogCapture log;
  Scene scene = load_obj(dir.write("m.obj", obj));
  ASSERT_EQ(scene.materials.size(), 7u);
  const Material& red = material_named(scene, "red");
  EXPECT_EQ(red.type, MaterialType::Diffuse);
  expect_near(red.base_color, {1, 0, 0});
  EXPECT_TRUE(red.double_sided);
  const Material& shiny = material_named(scene, "shiny");
  EXPECT_EQ(shiny.type, MaterialType::Phong);
  expect_near(shiny.specular, Rgb(0.3f));
  EXPECT_FLOAT_EQ(shiny.exponent, 50.f);
  const Material& mirror = material_named(scene, "mirror");
  EXPECT_EQ(mirror.type, MaterialType::Mirror);
  expect_near(mirror.base_color, Rgb(0.9f));
  const Material& glass = material_named(scene, "glass");
  EXPECT_EQ(glass.type, MaterialType::Dielectric);
  EXPECT_FLOAT_EQ(glass.ior, 1.33f);
  const Material& lamp = material_named(scene, "lamp");
  expect_near(lamp.emitted_radiance(), {5, 4, 3});
  const Material& faded = material_named(scene, "faded");
  EXPECT_EQ(faded.alpha_mode, Material::AlphaMode::Blend);
  EXPECT_FLOAT_EQ(faded.alpha, 0.25f);
  const Material& textured = material_named(scene, "textured");
  ASSERT_TRUE(textured.base_color_texture.valid());
  const Texture& tex = scene.textures.at(static_cast<size_t>(textured.base_color_texture.texture));
  EXPECT_FLOAT_EQ(tex.image->at(0, 0, 0), srgb8_to_linear(128));
  EXPECT_FLOAT_EQ(tex.image->at(0, 0, 2), 1.f);
  EXPECT_EQ(tex.source, (dir / "tex file.png").string());
  EXPECT_EQ(log.count("texture options of 'map_Kd' are ignored"), 1u);
}

TEST(Obj, ErrorsNameFileAndLine) {
  ScratchDir dir;
  auto expect_error = [&](const std::string& name, const std::string& text,
                          const std::string& where, const std::string& what) {
    fs::path file = dir.write(name, text);
    NR_EXPECT_THROW_MSG(load_obj(file), InputError, (dir / where).string());
    NR_EXPECT_THROW_MSG(load_obj(file), InputError, what);
  };
  expect_error("num.obj", "v 0 0 0\nv 0 x 0\n", "num.obj:2", "'x' is not a finite number");
  expect_error("range.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 5\n", "range.obj:4",
               "vertex index 5 is out of range");
  expect_error("zero.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 0 1 2\n", "zero.obj:4",
               "vertex index 0 is out of range");
  expect_error("rel.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf -1 -2 -4\n", "rel.obj:4",
               "vertex index -4");
  expect_error("vt.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1/1 2/1 3/1\n", "vt.obj:4",
               "texture coordinate index 1");
  expect_error("two.obj", "v 0 0 0\nv 1 0 0\nf 1 2\n", "two.obj:3", "at least 3 vertices");
  expect_error("mat.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl nope\nf 1 2 3\n", "mat.obj:4",
               "material 'nope'");
  expect_error("lib.obj", "# x\nmtllib none.mtl\n", "lib.obj:2", "none.mtl' not found");
  dir.write("bad.mtl", "newmtl a\nKd 1 zz 0\n");
  expect_error("mtl.obj", "mtllib bad.mtl\n", "bad.mtl:2", "'zz' is not a finite number");
  expect_error("empty.obj", "v 0 0 0\nv 1 0 0\nv 2 0 0\nf 1 2 3\n", "empty.obj",
               "no faces with area");
  NR_EXPECT_THROW_MSG(load_obj(dir / "absent.obj"), InputError, "not found");
}

/// A scene with each material type the writer maps, a mirrored and a rotated instance.
Scene round_trip_scene() {
  Scene s;
  s.source = "test";
  auto material = [&](const std::string& name, MaterialType type) {
    Material m;
    m.name = name;
    m.type = type;
    s.materials.push_back(m);
    return &s.materials.back();
  };
  material("matte", MaterialType::Diffuse)->base_color = {0.2f, 0.4f, 0.6f};
  Material* phong = material("plastic", MaterialType::Phong);
  phong->specular = Rgb(0.25f);
  phong->exponent = 20.f;
  material("chrome", MaterialType::Mirror)->base_color = Rgb(0.9f);
  material("glass", MaterialType::Dielectric)->ior = 1.7f;
  Material* lamp = material("lamp light", MaterialType::Diffuse);
  lamp->emission = {1, 2, 3};
  lamp->emission_strength = 2.f;

  Mesh quad;
  quad.name = "quad";
  quad.positions = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}};
  quad.normals = {{0, 0, 1}, {0, 0, 1}, {0, 0, 1}, {0, 0, 1}};
  quad.uvs = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
  quad.triangles = {{0, 1, 2}, {0, 2, 3}};
  quad.material = 0;
  s.meshes.push_back(quad);
  for (int m = 1; m < 5; ++m) {
    Mesh tri;
    tri.name = format("tri{}", m);
    tri.positions = {{0, 0, 1}, {2, 0, 1}, {0, 3, 1}};
    tri.triangles = {{0, 1, 2}};
    tri.material = m;
    s.meshes.push_back(tri);
  }
  s.instances.push_back({"plain", 0, Transform()});
  s.instances.push_back(
      {"moved", 0, Transform::translate({5, 0, 0}) * Transform::rotate(30, {0, 1, 0})});
  s.instances.push_back({"mirrored", 1, Transform::scale({-1, 1, 1})});
  for (int m = 2; m < 5; ++m)
    s.instances.push_back({format("i{}", m), m, Transform::translate({0, 0, float(m)})});
  return s;
}

TEST(Obj, WriteThenLoadGivesTheSameTrianglesAndMaterials) {
  ScratchDir dir;
  const Scene original = round_trip_scene();
  write_obj(original, dir / "scene.obj");
  EXPECT_TRUE(fs::exists(dir / "scene.mtl"));
  size_t n_files = 0;
  for (const auto& e : fs::directory_iterator(dir.path())) n_files += e.is_regular_file();
  EXPECT_EQ(n_files, 2u);  // no temporary files left behind
  const Scene loaded = load_obj(dir / "scene.obj");

  // Same world-space triangles, in order, with front faces on the same side.
  ASSERT_EQ(loaded.instances.size(), original.instances.size());
  for (size_t i = 0; i < original.instances.size(); ++i) {
    const Instance& oi = original.instances[i];
    const Mesh& om = original.meshes[static_cast<size_t>(oi.mesh)];
    const Mesh& lm = loaded.meshes[static_cast<size_t>(loaded.instances[i].mesh)];
    EXPECT_TRUE(loaded.instances[i].world_from_object.is_identity());
    ASSERT_EQ(lm.triangles.size(), om.triangles.size()) << oi.name;
    for (size_t t = 0; t < om.triangles.size(); ++t) {
      const Vec3u &ot = om.triangles[t], &lt = lm.triangles[t];
      std::vector<Vec3f> want, got;
      for (int k = 0; k < 3; ++k) {
        want.push_back(oi.world_from_object.point(om.positions[ot[k]]));
        got.push_back(lm.positions[lt[k]]);
      }
      Vec3f front = normalize(oi.world_from_object.normal(
          cross(om.positions[ot.y] - om.positions[ot.x], om.positions[ot.z] - om.positions[ot.x])));
      expect_near(normalize(cross(got[1] - got[0], got[2] - got[0])), front);
      for (const Vec3f& p : want) {  // same corners (the order may be reversed)
        bool found = false;
        for (const Vec3f& q : got) found |= length(p - q) < 1e-5f;
        EXPECT_TRUE(found) << oi.name << " corner " << p;
      }
    }
    EXPECT_EQ(lm.normals.empty(), om.normals.empty());
    EXPECT_EQ(lm.uvs.empty(), om.uvs.empty());
  }
  const Mesh& moved = loaded.meshes[static_cast<size_t>(loaded.instances[1].mesh)];
  for (const Vec3f& n : moved.normals)
    expect_near(n, normalize(original.instances[1].world_from_object.normal({0, 0, 1})));

  // Same materials (names without spaces).
  EXPECT_EQ(material_named(loaded, "matte").type, MaterialType::Diffuse);
  expect_near(material_named(loaded, "matte").base_color, {0.2f, 0.4f, 0.6f});
  const Material& plastic = material_named(loaded, "plastic");
  EXPECT_EQ(plastic.type, MaterialType::Phong);
  expect_near(plastic.specular, Rgb(0.25f));
  EXPECT_FLOAT_EQ(plastic.exponent, 20.f);
  EXPECT_EQ(material_named(loaded, "chrome").type, MaterialType::Mirror);
  expect_near(material_named(loaded, "chrome").base_color, Rgb(0.9f));
  EXPECT_EQ(material_named(loaded, "glass").type, MaterialType::Dielectric);
  EXPECT_FLOAT_EQ(material_named(loaded, "glass").ior, 1.7f);
  expect_near(material_named(loaded, "lamp_light").emitted_radiance(), {2, 4, 6});
}

}  // namespace
}  // namespace nrlab
