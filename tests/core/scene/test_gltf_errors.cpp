// nrlab-test-labels: unit
// Tests for the glTF loader's extension policy and its errors on bad input: every failure is
// an InputError naming the file and the problem, never a crash. The files are small JSON texts
// with the binary data in a base64 data URI, written by the tests.
#include <cmath>
#include <limits>

#include "core/base/error.h"
#include "core/base/format.h"
#include "core/base/log.h"
#include "core/scene/gltf_loader.h"
#include "tests/testing/testing.h"

namespace nrlab {
namespace {

using testing::ScratchDir;

using testing::base64;

/// A one-triangle glTF document whose parts a test can change.
struct Doc {
  std::vector<float> positions = {0, 0, 0, 1, 0, 0, 0, 1, 0};
  std::vector<uint16_t> indices = {0, 1, 2};
  std::string buffer_uri;  ///< empty: a data URI of the data
  int position_count = 3;  ///< the POSITION accessor's count
  std::string extra;       ///< more top-level members, each followed by a comma
  std::string materials;   ///< the "materials" array, or empty
  std::string node = R"({"mesh": 0})";
  bool with_mesh = true;

  std::string str() const {
    std::string bin(reinterpret_cast<const char*>(positions.data()), positions.size() * 4);
    const size_t idx_offset = bin.size();
    bin.append(reinterpret_cast<const char*>(indices.data()), indices.size() * 2);
    const std::string uri =
        buffer_uri.empty() ? "data:application/octet-stream;base64," + base64(bin) : buffer_uri;
    std::string s = R"({"asset": {"version": "2.0"}, )" + extra;
    s += format(R"("buffers": [{{"byteLength": {}, "uri": "{}"}}], )", bin.size(), uri);
    s += format(
        R"("bufferViews": [{{"buffer": 0, "byteLength": {}}}, {{"buffer": 0, "byteOffset": {}, "byteLength": {}}}], )",
        idx_offset, idx_offset, indices.size() * 2);
    s += format(
        R"("accessors": [{{"bufferView": 0, "componentType": 5126, "type": "VEC3", "count": {}}}, )"
        R"({{"bufferView": 1, "componentType": 5123, "type": "SCALAR", "count": {}}}], )",
        position_count, indices.size());
    if (!materials.empty()) s += R"("materials": )" + materials + ", ";
    if (with_mesh) {
      s += format(
          R"("meshes": [{{"name": "tri", "primitives": [{{"attributes": {{"POSITION": 0}}, "indices": 1{}}}]}}], )",
          materials.empty() ? "" : R"(, "material": 0)");
    }
    s += R"("nodes": [)" + node + R"(], "scenes": [{"nodes": [0]}]})";
    return s;
  }
};

using testing::LogCapture;

/// Expects load_gltf(`file`) to throw an InputError naming the file and containing `what`.
void expect_input_error(const fs::path& file, const std::string& what) {
  NR_EXPECT_THROW_MSG(load_gltf(file), InputError, file.string());
  NR_EXPECT_THROW_MSG(load_gltf(file), InputError, what);
}

TEST(GltfExtensions, UnknownAndKnownButIgnoredExtensionsWarnByName) {
  ScratchDir dir;
  Doc d;
  d.extra = R"("extensionsUsed": ["EXT_frobnicate", "KHR_materials_sheen"], )";
  // Not listed in extensionsUsed but present on a material: found as well.
  d.materials = R"([{"extensions": {"KHR_materials_clearcoat": {"clearcoatFactor": 1}}}])";
  LogCapture log;
  Scene scene = load_gltf(dir.write("ext.gltf", d.str()));
  EXPECT_EQ(scene.meshes.size(), 1u);
  EXPECT_EQ(log.count("unknown glTF extension 'EXT_frobnicate'"), 1u);
  EXPECT_EQ(log.count("'KHR_materials_sheen' is not supported"), 1u);
  EXPECT_EQ(log.count("'KHR_materials_clearcoat' is not supported"), 1u);
  EXPECT_EQ(log.count("ext.gltf"), log.warnings.size());  // every warning names the file
}

TEST(GltfExtensions, RequiredUnsupportedExtensionIsAnInputError) {
  ScratchDir dir;
  for (const char* ext : {"KHR_draco_mesh_compression", "EXT_meshopt_compression",
                          "KHR_texture_basisu", "EXT_unheard_of"}) {
    Doc d;
    d.extra = format(R"("extensionsUsed": ["{}"], "extensionsRequired": ["{}"], )", ext, ext);
    fs::path file = dir.write(std::string(ext) + ".gltf", d.str());
    expect_input_error(file, format("requires the glTF extension '{}'", ext));
  }
}

TEST(GltfExtensions, RequiredSupportedExtensionsLoadSilently) {
  ScratchDir dir;
  Doc d;
  d.extra =
      R"("extensionsUsed": ["KHR_mesh_quantization", "KHR_texture_transform", "KHR_lights_punctual"], )"
      R"("extensionsRequired": ["KHR_mesh_quantization", "KHR_texture_transform"], )";
  LogCapture log;
  EXPECT_EQ(load_gltf(dir.write("ok.gltf", d.str())).meshes.size(), 1u);
  EXPECT_TRUE(log.warnings.empty());
}

TEST(GltfErrors, MissingFile) {
  ScratchDir dir;
  expect_input_error(dir / "nowhere.gltf", "not found");
  expect_input_error(dir / "nowhere.glb", "not found");
}

TEST(GltfErrors, MalformedJson) {
  ScratchDir dir;
  expect_input_error(dir.write("broken.gltf", R"({"asset": {"version": "2.0"}, "meshes": [)"),
                     "cannot load glTF");
  // A GLB whose header is cut short.
  expect_input_error(dir.write("short.glb", std::string("glTF\x02\0\0\0", 8)), "cannot load glTF");
}

TEST(GltfErrors, MissingBuffer) {
  ScratchDir dir;
  Doc d;
  d.buffer_uri = "missing.bin";
  expect_input_error(dir.write("nobuf.gltf", d.str()), "missing.bin");
}

TEST(GltfErrors, AccessorOutOfRange) {
  ScratchDir dir;
  Doc d;
  d.position_count = 100;
  expect_input_error(dir.write("acc.gltf", d.str()), "accessor is out of range");
}

TEST(GltfErrors, IndexOutOfRange) {
  ScratchDir dir;
  Doc d;
  d.indices = {0, 1, 7};
  expect_input_error(dir.write("idx.gltf", d.str()), "index 7 (element 2) is out of range");
}

TEST(GltfErrors, NanAndInfiniteVertices) {
  ScratchDir dir;
  Doc d;
  d.positions[4] = std::numeric_limits<float>::quiet_NaN();
  expect_input_error(dir.write("nan.gltf", d.str()), "vertex 1 has a NaN or infinite position");
  d.positions[4] = std::numeric_limits<float>::infinity();
  expect_input_error(dir.write("inf.gltf", d.str()), "NaN or infinite position");
}

TEST(GltfErrors, NoMeshes) {
  ScratchDir dir;
  Doc d;
  d.with_mesh = false;
  d.node = "{}";
  expect_input_error(dir.write("empty.gltf", d.str()), "contains no meshes");
}

TEST(GltfErrors, ReferencesOutOfRange) {
  ScratchDir dir;
  Doc d;
  d.node = R"({"mesh": 5})";
  expect_input_error(dir.write("mesh.gltf", d.str()), "mesh index 5 is out of range");
  d.node = R"({"mesh": 0, "children": [9]})";
  expect_input_error(dir.write("child.gltf", d.str()), "node index 9 is out of range");
  d.node = R"({"mesh": 0, "children": [0]})";
  expect_input_error(dir.write("cycle.gltf", d.str()), "reached twice");
  Doc m;
  m.materials = R"([{"pbrMetallicRoughness": {"baseColorTexture": {"index": 3}}}])";
  expect_input_error(dir.write("tex.gltf", m.str()), "texture index 3 is out of range");
}

TEST(GltfErrors, MissingImageUsedByAMaterial) {
  ScratchDir dir;
  Doc d;
  d.extra = R"("images": [{"uri": "gone.png"}], "textures": [{"source": 0}], )";
  d.materials = R"([{"pbrMetallicRoughness": {"baseColorTexture": {"index": 0}}}])";
  expect_input_error(dir.write("img.gltf", d.str()), "image 0 ('gone.png') could not be loaded");
}

TEST(GltfErrors, BadMaterialAndLightValues) {
  ScratchDir dir;
  Doc d;
  d.materials = R"([{"extensions": {"KHR_materials_ior": {"ior": 0.5}}}])";
  expect_input_error(dir.write("ior.gltf", d.str()), "ior 0.5 is below 1");
  Doc l;
  l.extra = R"("extensions": {"KHR_lights_punctual": {"lights": [{"type": "spot", "spot": )"
            R"({"innerConeAngle": 0.8, "outerConeAngle": 0.4}}]}}, )";
  l.node = R"({"mesh": 0, "extensions": {"KHR_lights_punctual": {"light": 0}}})";
  expect_input_error(dir.write("spot.gltf", l.str()), "spot cone angles");
}

TEST(GltfErrors, SceneIsUnchangedWhenAppendThrows) {
  ScratchDir dir;
  Doc good;
  Scene scene;
  append_gltf(scene, dir.write("good.gltf", good.str()));
  Doc bad;
  bad.materials = R"([{"name": "m"}])";
  bad.indices = {0, 1, 9};
  EXPECT_THROW(append_gltf(scene, dir.write("bad.gltf", bad.str())), InputError);
  EXPECT_EQ(scene.meshes.size(), 1u);
  EXPECT_EQ(scene.materials.size(), 1u);
  EXPECT_EQ(scene.instances.size(), 1u);
}

}  // namespace
}  // namespace nrlab
