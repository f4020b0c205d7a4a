// Scene files that reference other files: mesh objects (OBJ, glTF), image textures and
// environment maps, with paths relative to the scene file.
#include "core/image/image_io.h"
#include "core/scene/load.h"
#include "tests/testing/testing.h"

namespace nrlab {
namespace {

const char* kTriangleObj =
    "mtllib tri.mtl\n"
    "v 0 0 0\nv 1 0 0\nv 0 1 0\n"
    "vt 0 0\nvt 1 0\nvt 0 1\n"
    "usemtl red\n"
    "f 1/1 2/2 3/3\n";

TEST(SceneFiles, MeshObjectsTexturesAndEnvironmentMaps) {
  testing::ScratchDir dir;
  dir.write("models/tri.obj", kTriangleObj);
  dir.write("models/tri.mtl", "newmtl red\nKd 0.8 0.1 0.1\n");
  Image tex(4, 2, 3, 0.5f);
  write_image(dir / "textures/t.png", tex);
  Image sky(8, 4, 3, 2.f);
  write_image(dir / "sky.hdr", sky);
  auto path = dir.write("scenes/s.yaml", R"(
textures:
  - {name: t, type: image, file: ../textures/t.png}
  - {name: data, type: image, file: ../textures/t.png, color_space: linear, wrap: clamp, filter: nearest}
materials:
  - {name: m, type: diffuse, base_color_texture: t}
objects:
  - {name: tri, type: mesh, file: ../models/tri.obj, transform: {translate: [0, 0, 1]}}
  - {name: tri2, type: instance, of: tri, transform: {translate: [5, 0, 0]}}
  - {name: tri3, type: mesh, file: ../models/tri.obj, material: m, smooth_normals: true}
environment: {type: image, file: ../sky.hdr, scale: 0.5, rotation: 90}
)");
  Scene s = load_scene(path.string());
  ASSERT_EQ(s.instances.size(), 3u);
  EXPECT_EQ(s.instances[0].world_from_object.point({0, 0, 0}), Vec3f(0, 0, 1));
  // The instance places the file's mesh again, relative to the new transform.
  EXPECT_EQ(s.instances[1].mesh, s.instances[0].mesh);
  EXPECT_EQ(s.instances[1].world_from_object.point({0, 0, 0}), Vec3f(5, 0, 0));
  EXPECT_EQ(
      s.materials[static_cast<size_t>(s.meshes[static_cast<size_t>(s.instances[2].mesh)].material)]
          .name,
      "m");
  ASSERT_EQ(s.textures.size(), 2u);
  // sRGB decode of the PNG's stored value for linear 0.5, versus the raw stored value.
  EXPECT_NEAR(s.textures[0].image->at(0, 0, 0), 0.5f, 5e-3f);  // 8-bit sRGB step near 0.5
  EXPECT_NEAR(s.textures[1].image->at(0, 0, 0), 188.f / 255.f, 1e-6f);
  EXPECT_EQ(s.textures[1].wrap_u, TextureWrap::Clamp);
  EXPECT_EQ(s.environment.type, Environment::Type::Image);
  EXPECT_FLOAT_EQ(s.environment.radiance.x, 0.5f);
  EXPECT_NEAR(s.environment.image->at(3, 2, 1), 2.f, 0.02f);
  Vec3f rotated = s.environment.world_from_env.vector({0, 0, -1});
  EXPECT_NEAR(rotated.x, -1.f, 1e-6f);

  // A model file is also a scene on its own.
  Scene obj = load_scene((dir / "models/tri.obj").string());
  EXPECT_EQ(obj.stats().triangles, 1u);
}

TEST(SceneFiles, MissingAndBadFilesNameThemselves) {
  testing::ScratchDir dir;
  dir.write("bad.png", "not a png at all");
  struct Case {
    std::string yaml, message;
  };
  const Case cases[] = {
      {"objects: [{type: mesh, file: nope.obj}]\n", "nope.obj"},
      {"objects: [{type: mesh, file: x.stl}]\n", "mesh files must be .gltf, .glb or .obj"},
      {"textures: [{name: t, type: image, file: missing.png}]\n", "missing.png"},
      {"textures: [{name: t, type: image, file: bad.png}]\n", "bad.png"},
      {"environment: {type: image, file: none.hdr}\n", "none.hdr"},
  };
  for (const auto& c : cases) {
    auto path = dir.write("s.yaml", c.yaml);
    try {
      load_scene(path.string());
      ADD_FAILURE() << "no error for " << c.yaml;
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find(c.message), std::string::npos) << e.what();
    }
  }
  NR_EXPECT_THROW_MSG(load_scene((dir / "scene.fbx").string()), InputError,
                      "scene.fbx: scene file not found");
  dir.write("scene.fbx", "x");
  NR_EXPECT_THROW_MSG(load_scene((dir / "scene.fbx").string()), InputError,
                      "unsupported scene format");
}

}  // namespace
}  // namespace nrlab
