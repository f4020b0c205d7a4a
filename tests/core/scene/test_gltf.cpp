// nrlab-test-labels: unit
// Tests for the glTF loader: hierarchy and instancing, accessor decoding, topology, materials
// and textures, cameras and lights, GLB and external buffers. Every file is written by the
// test itself (JSON built with nrlab::Json, binary data in base64 data URIs, a .bin or a GLB).
#include <cmath>
#include <cstring>
#include <fstream>
#include <map>

#include <OpenImageIO/imageio.h>

#include "core/base/json.h"
#include "core/base/log.h"
#include "core/image/color.h"
#include "core/scene/gltf_loader.h"
#include "tests/testing/testing.h"

namespace nrlab {
namespace {

using testing::ScratchDir;

constexpr int kByte = 5120, kUByte = 5121, kShort = 5122, kUShort = 5123, kUInt = 5125,
              kFloat = 5126;

Json obj(std::initializer_list<std::pair<std::string, Json>> kv) {
  return Json(Json::Object(kv));
}
Json arr(std::initializer_list<Json> v) {
  return Json(Json::Array(v));
}

using testing::base64;

template <class T>
std::string bytes_of(const std::vector<T>& v) {
  return std::string(reinterpret_cast<const char*>(v.data()), v.size() * sizeof(T));
}

/// Builds a glTF document with one binary buffer, written as .gltf (data URI or .bin) or .glb.
class GltfBuilder {
 public:
  /// Appends `value` to the top-level array `key`; returns its index.
  int add(const std::string& key, Json value) {
    auto& a = m_arrays[key];
    a.push_back(std::move(value));
    return static_cast<int>(a.size()) - 1;
  }
  /// Sets a top-level member that is not an array of objects (scene, extensions...).
  void set(const std::string& key, Json value) { m_extra.set(key, std::move(value)); }
  /// Appends bytes (4-byte aligned) as a bufferView; returns its index.
  int view(const std::string& bytes, size_t stride = 0) {
    while (m_bin.size() % 4) m_bin.push_back('\0');
    Json v = obj({{"buffer", 0}, {"byteOffset", m_bin.size()}, {"byteLength", bytes.size()}});
    if (stride) v.set("byteStride", stride);
    m_bin += bytes;
    return add("bufferViews", std::move(v));
  }
  int accessor(int view_index, size_t offset, int ctype, const std::string& type, size_t count,
               bool normalized = false) {
    Json a = obj({{"componentType", ctype}, {"type", type}, {"count", count}});
    if (view_index >= 0) a.set("bufferView", view_index);
    if (offset) a.set("byteOffset", offset);
    if (normalized) a.set("normalized", true);
    return add("accessors", std::move(a));
  }
  /// A tightly packed accessor holding `v`.
  template <class T>
  int data(const std::vector<T>& v, int ctype, const std::string& type, bool normalized = false) {
    const size_t n = type == "SCALAR" ? 1 : static_cast<size_t>(type.back() - '0');
    return accessor(view(bytes_of(v)), 0, ctype, type, v.size() / n, normalized);
  }
  /// A mesh with one triangle primitive from float positions and optional extra attributes.
  int mesh(const std::vector<float>& positions, const std::vector<uint16_t>& indices = {},
           int material = -1, Json::Object extra_attributes = {}) {
    Json attributes = obj({{"POSITION", data(positions, kFloat, "VEC3")}});
    for (auto& [k, v] : extra_attributes) attributes.set(k, v);
    Json prim = obj({{"attributes", attributes}});
    if (!indices.empty()) prim.set("indices", data(indices, kUShort, "SCALAR"));
    if (material >= 0) prim.set("material", material);
    return add("meshes", obj({{"primitives", arr({prim})}}));
  }
  /// The document with buffer 0 at `uri` (none for GLB).
  std::string json(const std::optional<std::string>& uri) const {
    Json doc = obj({{"asset", obj({{"version", "2.0"}})}});
    for (const auto& [k, v] : m_extra.as_object()) doc.set(k, v);
    for (const auto& [k, v] : m_arrays) doc.set(k, Json(v));
    if (!m_arrays.count("scenes") && !m_extra.find("scenes") && m_arrays.count("nodes")) {
      Json nodes = Json::array();
      for (size_t i = 0; i < m_arrays.at("nodes").size(); ++i) nodes.push_back(i);
      doc.set("scenes", arr({obj({{"nodes", nodes}})}));
    }
    Json buffer = obj({{"byteLength", m_bin.size()}});
    if (uri) buffer.set("uri", *uri);
    if (!m_bin.empty()) doc.set("buffers", arr({buffer}));
    return doc.dump(2);
  }
  fs::path write_gltf(const ScratchDir& dir, const std::string& name, bool embed) const {
    if (embed)
      return dir.write(name + ".gltf",
                       json("data:application/octet-stream;base64," + base64(m_bin)));
    std::ofstream(dir / (name + ".bin"), std::ios::binary) << m_bin;
    return dir.write(name + ".gltf", json(name + ".bin"));
  }
  fs::path write_glb(const ScratchDir& dir, const std::string& name) const {
    std::string js = json(std::nullopt), bin = m_bin;
    while (js.size() % 4) js += ' ';
    while (bin.size() % 4) bin += '\0';
    auto u32 = [](uint32_t v) { return std::string(reinterpret_cast<const char*>(&v), 4); };
    std::string glb =
        "glTF" + u32(2) + u32(static_cast<uint32_t>(12 + 8 + js.size() + 8 + bin.size()));
    glb += u32(static_cast<uint32_t>(js.size())) + "JSON" + js;
    glb += u32(static_cast<uint32_t>(bin.size())) + std::string("BIN\0", 4) + bin;
    fs::path p = dir / (name + ".glb");
    std::ofstream(p, std::ios::binary) << glb;
    return p;
  }

 private:
  std::map<std::string, Json::Array> m_arrays;
  Json m_extra = Json::object();
  std::string m_bin;
};

using testing::LogCapture;

/// Writes an 8-bit PNG with OpenImageIO and returns its bytes.
std::string write_png(const fs::path& path, int w, int h, int channels,
                      const std::vector<uint8_t>& px) {
  auto out = OIIO::ImageOutput::create(path.string());
  EXPECT_TRUE(out);
  OIIO::ImageSpec spec(w, h, channels, OIIO::TypeDesc::UINT8);
  EXPECT_TRUE(out->open(path.string(), spec));
  EXPECT_TRUE(out->write_image(OIIO::TypeDesc::UINT8, px.data()));
  out->close();
  return read_file(path);
}

using testing::expect_near;

const std::vector<float> kTriangle = {0, 0, 0, 1, 0, 0, 0, 1, 0};

TEST(Gltf, InstancedMeshWithTrsAndMatrixNodes) {
  ScratchDir dir;
  GltfBuilder b;
  int mesh = b.mesh(kTriangle);
  const float s = std::sqrt(0.5f);
  // Node 0: TRS (90 degrees about z, scale 2, translation). Node 1: matrix with a child node 2.
  b.add("nodes", obj({{"name", "trs"},
                      {"mesh", mesh},
                      {"translation", arr({1, 2, 3})},
                      {"rotation", arr({0, 0, s, s})},
                      {"scale", arr({2, 2, 2})}}));
  b.add("nodes", obj({{"name", "matrix"},
                      {"mesh", mesh},
                      {"children", arr({2})},
                      {"matrix", arr({1, 0, 0, 0, 0, 3, 0, 0, 0, 0, 1, 0, 5, 0, 0, 1})}}));
  b.add("nodes", obj({{"name", "child"}, {"mesh", mesh}, {"translation", arr({0, 0, 1})}}));
  b.set("scenes", arr({obj({{"nodes", arr({0, 1})}})}));
  Scene scene = load_gltf(b.write_gltf(dir, "inst", true));

  ASSERT_EQ(scene.meshes.size(), 1u);  // stored once
  ASSERT_EQ(scene.instances.size(), 3u);
  for (const auto& inst : scene.instances) EXPECT_EQ(inst.mesh, 0);
  EXPECT_EQ(scene.instances[0].name, "trs");
  expect_near(scene.instances[0].world_from_object.point({1, 0, 0}), {1, 4, 3});
  expect_near(scene.instances[1].world_from_object.point({0, 1, 0}), {5, 3, 0});
  expect_near(scene.instances[2].world_from_object.point({1, 0, 0}), {6, 0, 1});
  expect_near(scene.instances[2].world_from_object.point({0, 1, 0}), {5, 3, 1});
  // No material: one grey Pbr default. No NORMAL: flat shading (normals empty).
  ASSERT_EQ(scene.materials.size(), 1u);
  EXPECT_EQ(scene.materials[0].type, MaterialType::Pbr);
  expect_near(scene.materials[0].base_color, Rgb(0.8f));
  EXPECT_TRUE(scene.meshes[0].normals.empty());
  EXPECT_EQ(scene.source, (dir / "inst.gltf").string());
}

TEST(Gltf, AppendOffsetsIndicesAndAppliesWorldFromFile) {
  ScratchDir dir;
  GltfBuilder b;
  b.add("materials",
        obj({{"name", "red"},
             {"pbrMetallicRoughness", obj({{"baseColorFactor", arr({1, 0, 0, 1})}})}}));
  b.add("nodes", obj({{"mesh", b.mesh(kTriangle, {0, 1, 2}, 0)}}));
  fs::path file = b.write_gltf(dir, "a", false);
  Scene scene;
  append_gltf(scene, file);
  append_gltf(scene, file, Transform::translate({10, 0, 0}));
  ASSERT_EQ(scene.meshes.size(), 2u);
  ASSERT_EQ(scene.materials.size(), 2u);
  EXPECT_EQ(scene.meshes[1].material, 1);
  EXPECT_EQ(scene.instances[1].mesh, 1);
  expect_near(scene.instances[1].world_from_object.point({0, 0, 0}), {10, 0, 0});
  EXPECT_EQ(scene.materials[1].name, "red");
}

TEST(Gltf, AllComponentTypesNormalizedAndByteStride) {
  ScratchDir dir;
  GltfBuilder b;
  // Primitive 0: float positions and normals interleaved (byteStride 24), UNSIGNED_BYTE indices,
  // normalized UNSIGNED_BYTE UVs.
  std::vector<float> inter = {0, 0, 0, 0, 0, 1, 2, 0, 0, 0, 0, 1, 0, 2, 0, 0, 0, 1};
  int v = b.view(bytes_of(inter), 24);
  int pos0 = b.accessor(v, 0, kFloat, "VEC3", 3), nrm0 = b.accessor(v, 12, kFloat, "VEC3", 3);
  int uv0 = b.data(std::vector<uint8_t>{0, 0, 255, 0, 0, 51}, kUByte, "VEC2", true);
  int idx0 = b.data(std::vector<uint8_t>{0, 1, 2}, kUByte, "SCALAR");
  Json p0 = obj({{"attributes", obj({{"POSITION", pos0}, {"NORMAL", nrm0}, {"TEXCOORD_0", uv0}})},
                 {"indices", idx0}});
  // Primitive 1 (KHR_mesh_quantization): SHORT positions, normalized BYTE normals, normalized
  // UNSIGNED_SHORT UVs, UNSIGNED_SHORT indices.
  int pos1 = b.data(std::vector<int16_t>{0, 0, 0, -300, 0, 0, 0, 300, 0}, kShort, "VEC3");
  int nrm1 = b.data(std::vector<int8_t>{0, 0, -128, 0, 0, 127, 0, 0, 127}, kByte, "VEC3", true);
  int uv1 = b.data(std::vector<uint16_t>{65535, 0, 0, 65535, 0, 0}, kUShort, "VEC2", true);
  int idx1 = b.data(std::vector<uint16_t>{0, 2, 1}, kUShort, "SCALAR");
  Json p1 = obj({{"attributes", obj({{"POSITION", pos1}, {"NORMAL", nrm1}, {"TEXCOORD_0", uv1}})},
                 {"indices", idx1}});
  // Primitive 2: UNSIGNED_BYTE positions, normalized SHORT normals, normalized BYTE UVs,
  // UNSIGNED_INT indices.
  int pos2 = b.data(std::vector<uint8_t>{0, 0, 0, 200, 0, 0, 0, 200, 0}, kUByte, "VEC3");
  int nrm2 =
      b.data(std::vector<int16_t>{0, 0, 32767, 0, 0, 32767, 0, 0, -32768}, kShort, "VEC3", true);
  int uv2 = b.data(std::vector<int8_t>{127, -127, 0, 64, 0, 0}, kByte, "VEC2", true);
  int idx2 = b.data(std::vector<uint32_t>{0, 1, 2}, kUInt, "SCALAR");
  Json p2 = obj({{"attributes", obj({{"POSITION", pos2}, {"NORMAL", nrm2}, {"TEXCOORD_0", uv2}})},
                 {"indices", idx2}});
  b.add("nodes",
        obj({{"mesh", b.add("meshes", obj({{"name", "q"}, {"primitives", arr({p0, p1, p2})}}))}}));
  b.set("extensionsUsed", arr({"KHR_mesh_quantization"}));
  b.set("extensionsRequired", arr({"KHR_mesh_quantization"}));
  Scene scene = load_gltf(b.write_gltf(dir, "types", true));

  ASSERT_EQ(scene.meshes.size(), 3u);
  ASSERT_EQ(scene.instances.size(), 3u);
  const Mesh& m0 = scene.meshes[0];
  EXPECT_EQ(m0.name, "q/0");
  expect_near(m0.positions[1], {2, 0, 0});
  expect_near(m0.normals[2], {0, 0, 1});
  EXPECT_FLOAT_EQ(m0.uvs[1].x, 1.f);
  EXPECT_FLOAT_EQ(m0.uvs[2].y, 0.2f);
  const Mesh& m1 = scene.meshes[1];
  expect_near(m1.positions[1], {-300, 0, 0});
  expect_near(m1.normals[0], {0, 0, -1});  // -128 clamps to -1
  expect_near(m1.normals[1], {0, 0, 1});
  EXPECT_FLOAT_EQ(m1.uvs[0].x, 1.f);
  EXPECT_EQ(m1.triangles[0], (Vec3u{0, 2, 1}));
  const Mesh& m2 = scene.meshes[2];
  expect_near(m2.positions[2], {0, 200, 0});
  expect_near(m2.normals[2], {0, 0, -1});
  EXPECT_FLOAT_EQ(m2.uvs[0].x, 1.f);
  EXPECT_FLOAT_EQ(m2.uvs[0].y, -1.f);
  EXPECT_NEAR(m2.uvs[1].y, 64.f / 127.f, 1e-6f);
}

TEST(Gltf, SparseAccessorsWithAndWithoutBufferView) {
  ScratchDir dir;
  GltfBuilder b;
  int pos = b.data(std::vector<float>{0, 0, 0, 9, 9, 9, 0, 1, 0}, kFloat, "VEC3");
  int sparse_idx = b.view(bytes_of(std::vector<uint16_t>{1}));
  int sparse_val = b.view(bytes_of(std::vector<float>{1, 0, 0}));
  Json sparse = obj({{"count", 1},
                     {"indices", obj({{"bufferView", sparse_idx}, {"componentType", kUShort}})},
                     {"values", obj({{"bufferView", sparse_val}})}});
  b.add("accessors", obj({{"bufferView", 0},
                          {"componentType", kFloat},
                          {"type", "VEC3"},
                          {"count", 3},
                          {"sparse", sparse}}));
  // Without a bufferView: zeros, then vertices 1 and 2 substituted.
  int idx2 = b.view(bytes_of(std::vector<uint8_t>{1, 2}));
  int val2 = b.view(bytes_of(std::vector<float>{3, 0, 0, 0, 3, 0}));
  Json sparse2 = obj({{"count", 2},
                      {"indices", obj({{"bufferView", idx2}, {"componentType", kUByte}})},
                      {"values", obj({{"bufferView", val2}})}});
  int zeros =
      b.add("accessors",
            obj({{"componentType", kFloat}, {"type", "VEC3"}, {"count", 3}, {"sparse", sparse2}}));
  Json p0 = obj({{"attributes", obj({{"POSITION", pos + 1}})}});
  Json p1 = obj({{"attributes", obj({{"POSITION", zeros}})}});
  b.add("nodes", obj({{"mesh", b.add("meshes", obj({{"primitives", arr({p0, p1})}}))}}));
  Scene scene = load_gltf(b.write_gltf(dir, "sparse", true));
  ASSERT_EQ(scene.meshes.size(), 2u);
  expect_near(scene.meshes[0].positions[1], {1, 0, 0});
  expect_near(scene.meshes[0].positions[2], {0, 1, 0});
  expect_near(scene.meshes[1].positions[0], {0, 0, 0});
  expect_near(scene.meshes[1].positions[2], {0, 3, 0});
}

TEST(Gltf, StripsAndFansConvertedPointsSkipped) {
  ScratchDir dir;
  GltfBuilder b;
  int strip = b.data(std::vector<float>{0, 0, 0, 1, 0, 0, 0, 1, 0, 1, 1, 0}, kFloat, "VEC3");
  int fan =
      b.data(std::vector<float>{0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0, -1, 1, 0}, kFloat, "VEC3");
  Json ps = obj({{"attributes", obj({{"POSITION", strip}})}, {"mode", 5}});
  Json pf = obj({{"attributes", obj({{"POSITION", fan}})}, {"mode", 6}});
  Json pp = obj({{"attributes", obj({{"POSITION", fan}})}, {"mode", 0}});
  b.add(
      "nodes",
      obj({{"mesh", b.add("meshes", obj({{"name", "topo"}, {"primitives", arr({ps, pf, pp})}}))}}));
  LogCapture log;
  Scene scene = load_gltf(b.write_gltf(dir, "topo", true));
  ASSERT_EQ(scene.meshes.size(), 2u);
  EXPECT_EQ(scene.meshes[0].triangles, (std::vector<Vec3u>{{0, 1, 2}, {1, 3, 2}}));
  EXPECT_EQ(scene.meshes[1].triangles, (std::vector<Vec3u>{{1, 2, 0}, {2, 3, 0}, {3, 4, 0}}));
  // Every strip and fan triangle faces +z, like the vertex order suggests.
  for (const Mesh& m : scene.meshes)
    for (size_t i = 0; i < m.triangles.size(); ++i) {
      const Vec3u& t = m.triangles[i];
      EXPECT_GT(cross(m.positions[t.y] - m.positions[t.x], m.positions[t.z] - m.positions[t.x]).z,
                0);
    }
  EXPECT_EQ(log.count("point or line primitives"), 1u);
}

TEST(Gltf, GlbExternalBinAndDataUriLoadTheSame) {
  ScratchDir dir;
  GltfBuilder b;
  b.add("nodes", obj({{"mesh", b.mesh({0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0}, {0, 1, 2, 0, 2, 3})}}));
  Scene a = load_gltf(b.write_gltf(dir, "embedded", true));
  Scene e = load_gltf(b.write_gltf(dir, "external", false));
  Scene g = load_gltf(b.write_glb(dir, "binary"));
  for (const Scene* s : {&e, &g}) {
    ASSERT_EQ(s->meshes.size(), 1u);
    EXPECT_EQ(s->meshes[0].positions, a.meshes[0].positions);
    EXPECT_EQ(s->meshes[0].triangles, a.meshes[0].triangles);
  }
  EXPECT_EQ(a.meshes[0].triangles.size(), 2u);
}

TEST(Gltf, TexturesDecodeSrgbForColourAndLinearForData) {
  ScratchDir dir;
  GltfBuilder b;
  // 2x2 RGB image: the same glTF texture is base colour (sRGB) and metallic-roughness (linear).
  write_png(dir / "tex.png", 2, 2, 3, {128, 64, 255, 0, 255, 32, 10, 20, 30, 200, 100, 50});
  std::string emissive_png = write_png(dir / "emit.png", 1, 1, 1, {188});
  b.add("images", obj({{"uri", "tex.png"}}));
  b.add("images", obj({{"uri", "data:image/png;base64," + base64(emissive_png)}}));
  b.add("samplers", obj({{"wrapS", 33071}, {"wrapT", 33648}, {"magFilter", 9728}}));
  b.add("textures", obj({{"source", 0}, {"sampler", 0}}));
  b.add("textures", obj({{"source", 1}}));
  Json pbr = obj({{"baseColorTexture", obj({{"index", 0}})},
                  {"metallicRoughnessTexture", obj({{"index", 0}})},
                  {"metallicFactor", 0.5},
                  {"roughnessFactor", 0.25}});
  b.add("materials", obj({{"pbrMetallicRoughness", pbr},
                          {"normalTexture", obj({{"index", 0}, {"scale", 0.5}})},
                          {"emissiveTexture", obj({{"index", 1}, {"texCoord", 1}})},
                          {"emissiveFactor", arr({1, 1, 1})}}));
  Json::Object uvs = {
      {"TEXCOORD_0", b.data(std::vector<float>{0, 0, 1, 0, 0, 1}, kFloat, "VEC2")},
      {"TEXCOORD_1", b.data(std::vector<float>{0.5f, 0.5f, 1, 1, 0, 0}, kFloat, "VEC2")}};
  b.add("nodes", obj({{"mesh", b.mesh(kTriangle, {}, 0, uvs)}}));
  Scene scene = load_gltf(b.write_gltf(dir, "tex", true));

  ASSERT_EQ(scene.textures.size(), 3u);  // tex.png twice (sRGB and linear), emit.png once
  const Material& m = scene.materials.at(0);
  ASSERT_TRUE(m.base_color_texture.valid() && m.roughness_texture.valid() &&
              m.metallic_texture.valid());
  const Texture& colour = scene.textures[static_cast<size_t>(m.base_color_texture.texture)];
  const Texture& data = scene.textures[static_cast<size_t>(m.roughness_texture.texture)];
  EXPECT_NE(m.base_color_texture.texture, m.roughness_texture.texture);
  EXPECT_EQ(m.roughness_texture.texture, m.metallic_texture.texture);
  EXPECT_EQ(m.normal_texture.texture, m.roughness_texture.texture);  // normals are data too
  EXPECT_EQ(m.roughness_texture.channel, 1);                         // G
  EXPECT_EQ(m.metallic_texture.channel, 2);                          // B
  EXPECT_FLOAT_EQ(m.roughness, 0.25f);
  EXPECT_FLOAT_EQ(m.metallic, 0.5f);
  EXPECT_FLOAT_EQ(m.normal_scale, 0.5f);
  EXPECT_FLOAT_EQ(colour.image->at(0, 0, 0), srgb8_to_linear(128));
  EXPECT_FLOAT_EQ(colour.image->at(1, 1, 1), srgb8_to_linear(100));
  EXPECT_FLOAT_EQ(data.image->at(0, 0, 1), 64.f / 255.f);
  EXPECT_FLOAT_EQ(data.image->at(1, 0, 2), 32.f / 255.f);
  EXPECT_EQ(colour.wrap_u, TextureWrap::Clamp);
  EXPECT_EQ(colour.wrap_v, TextureWrap::Mirror);
  EXPECT_EQ(colour.filter, TextureFilter::Nearest);
  EXPECT_EQ(colour.source, (dir / "tex.png").string());
  // Grey emission image: broadcast to RGB, sRGB-decoded, read through TEXCOORD_1.
  const Texture& emit = scene.textures[static_cast<size_t>(m.emission_texture.texture)];
  EXPECT_EQ(emit.image->channels(), 3);
  EXPECT_FLOAT_EQ(emit.image->at(0, 0, 2), srgb8_to_linear(188));
  EXPECT_EQ(m.emission_texture.uv_set, 1);
  ASSERT_EQ(scene.meshes[0].uvs1.size(), 3u);
  EXPECT_FLOAT_EQ(scene.meshes[0].uvs1[0].x, 0.5f);
}

TEST(Gltf, EmissiveStrengthAlphaAndSides) {
  ScratchDir dir;
  GltfBuilder b;
  // Blender's example: Cycles strength 15, colour (1, 0.85, 0.6) renders (15, 12.75, 9).
  b.add("materials",
        obj({{"name", "lamp"},
             {"emissiveFactor", arr({1, 0.85, 0.6})},
             {"extensions",
              obj({{"KHR_materials_emissive_strength", obj({{"emissiveStrength", 15}})}})},
             {"alphaMode", "MASK"},
             {"alphaCutoff", 0.3}}));
  b.add("materials",
        obj({{"doubleSided", true},
             {"alphaMode", "BLEND"},
             {"pbrMetallicRoughness", obj({{"baseColorFactor", arr({0.2, 0.4, 0.6, 0.5})}})}}));
  b.add("nodes", obj({{"mesh", b.mesh(kTriangle, {}, 0)}}));
  b.add("nodes", obj({{"mesh", b.mesh(kTriangle, {}, 1)}}));
  b.set("extensionsUsed", arr({"KHR_materials_emissive_strength"}));
  LogCapture log;
  Scene scene = load_gltf(b.write_gltf(dir, "emit", true));
  EXPECT_TRUE(log.warnings.empty());
  const Material& lamp = scene.materials.at(0);
  expect_near(lamp.emitted_radiance(), {15, 12.75f, 9});
  EXPECT_FLOAT_EQ(lamp.emission_strength, 15.f);
  EXPECT_FALSE(lamp.double_sided);  // one-sided emitter: emits from the front only
  EXPECT_EQ(lamp.alpha_mode, Material::AlphaMode::Mask);
  EXPECT_FLOAT_EQ(lamp.alpha_cutoff, 0.3f);
  const Material& glassy = scene.materials.at(1);
  EXPECT_TRUE(glassy.double_sided);
  EXPECT_EQ(glassy.alpha_mode, Material::AlphaMode::Blend);
  EXPECT_FLOAT_EQ(glassy.alpha, 0.5f);
  expect_near(glassy.base_color, {0.2f, 0.4f, 0.6f});
  EXPECT_EQ(scene.stats().emissive_triangles, 1u);
}

TEST(Gltf, TransmissionIorAndVolume) {
  ScratchDir dir;
  GltfBuilder b;
  auto ext = [](Json::Object o) { return obj({{"extensions", Json(std::move(o))}}); };
  // Thin glass: transmission only, ior omitted (Blender omits 1.5).
  b.add("materials", ext({{"KHR_materials_transmission", obj({{"transmissionFactor", 1}})}}));
  // Solid glass: transmission, ior and volume with a thickness.
  b.add("materials",
        ext({{"KHR_materials_transmission", obj({{"transmissionFactor", 0.9}})},
             {"KHR_materials_ior", obj({{"ior", 1.33}})},
             {"KHR_materials_volume", obj({{"thicknessFactor", 0.5},
                                           {"attenuationDistance", 2},
                                           {"attenuationColor", arr({1, 0.5, 0.25})}})}}));
  // A volume without thicknessFactor (default 0) still means a solid object.
  b.add("materials", ext({{"KHR_materials_transmission", obj({{"transmissionFactor", 1}})},
                          {"KHR_materials_volume", obj({})}}));
  for (int i = 0; i < 3; ++i) b.add("nodes", obj({{"mesh", b.mesh(kTriangle, {}, i)}}));
  b.set("extensionsUsed",
        arr({"KHR_materials_transmission", "KHR_materials_ior", "KHR_materials_volume"}));
  Scene scene = load_gltf(b.write_gltf(dir, "glass", true));
  const Material& thin = scene.materials.at(0);
  EXPECT_EQ(thin.type, MaterialType::Pbr);
  EXPECT_FLOAT_EQ(thin.transmission, 1.f);
  EXPECT_FLOAT_EQ(thin.ior, 1.5f);
  EXPECT_TRUE(thin.thin_walled);
  EXPECT_TRUE(thin.is_transmissive());
  const Material& solid = scene.materials.at(1);
  EXPECT_FLOAT_EQ(solid.transmission, 0.9f);
  EXPECT_FLOAT_EQ(solid.ior, 1.33f);
  EXPECT_FALSE(solid.thin_walled);
  EXPECT_FLOAT_EQ(solid.thickness, 0.5f);
  EXPECT_FLOAT_EQ(solid.attenuation_distance, 2.f);
  expect_near(solid.attenuation_color, {1, 0.5f, 0.25f});
  EXPECT_FALSE(scene.materials.at(2).thin_walled);
}

TEST(Gltf, CamerasAndPunctualLightsWithWorldTransforms) {
  ScratchDir dir;
  GltfBuilder b;
  const float s = std::sqrt(0.5f);
  b.add("cameras",
        obj({{"name", "persp"},
             {"type", "perspective"},
             {"perspective",
              obj({{"yfov", 0.5}, {"aspectRatio", 1.5}, {"znear", 0.1}, {"zfar", 100}})}}));
  b.add("cameras",
        obj({{"type", "orthographic"},
             {"orthographic", obj({{"xmag", 2}, {"ymag", 1}, {"znear", 0}, {"zfar", 10}})}}));
  Json lights = arr({obj({{"name", "bulb"},
                          {"type", "point"},
                          {"color", arr({1, 0.5, 0.25})},
                          {"intensity", 683}}),
                     obj({{"type", "spot"},
                          {"intensity", 1366},
                          {"spot", obj({{"innerConeAngle", 0.2}, {"outerConeAngle", 0.5}})}}),
                     obj({{"name", "sun"}, {"type", "directional"}, {"intensity", 1366}})});
  b.set("extensions", obj({{"KHR_lights_punctual", obj({{"lights", lights}})}}));
  b.set("extensionsUsed", arr({"KHR_lights_punctual"}));
  auto light = [](int i) { return obj({{"KHR_lights_punctual", obj({{"light", i}})}}); };
  b.add("nodes", obj({{"mesh", b.mesh(kTriangle)}}));
  // Camera 0: 90 degrees about +y (looks down -x), at (1, 2, 3). Camera 1 under a parent scale 2.
  b.add("nodes",
        obj({{"camera", 0}, {"translation", arr({1, 2, 3})}, {"rotation", arr({0, s, 0, s})}}));
  b.add("nodes", obj({{"scale", arr({2, 2, 2})}, {"children", arr({3})}}));
  b.add("nodes", obj({{"camera", 1}}));
  b.add("nodes", obj({{"translation", arr({0, 5, 0})}, {"extensions", light(0)}}));
  // Spot and sun: -90 degrees about +x, so local -z points down (-y).
  b.add("nodes", obj({{"translation", arr({0, 3, 0})},
                      {"rotation", arr({-s, 0, 0, s})},
                      {"extensions", light(1)}}));
  b.add("nodes", obj({{"rotation", arr({-s, 0, 0, s})}, {"extensions", light(2)}}));
  b.set("scenes", arr({obj({{"nodes", arr({0, 1, 2, 4, 5, 6})}})}));
  fs::path file = b.write_gltf(dir, "cam", true);
  Scene scene = load_gltf(file);

  ASSERT_EQ(scene.cameras.size(), 2u);
  const CameraDesc& c = scene.cameras[0];
  EXPECT_EQ(c.name, "persp");
  EXPECT_EQ(c.projection, CameraDesc::Projection::Perspective);
  EXPECT_NEAR(c.fov_y_deg, 0.5f * 180.f / kPi, 1e-4f);
  EXPECT_FLOAT_EQ(c.aspect, 1.5f);
  EXPECT_FLOAT_EQ(c.znear, 0.1f);
  EXPECT_FLOAT_EQ(c.zfar, 100.f);
  expect_near(c.world_from_camera.point({0, 0, 0}), {1, 2, 3});
  expect_near(c.world_from_camera.vector({0, 0, -1}), {-1, 0, 0});
  expect_near(c.world_from_camera.vector({0, 1, 0}), {0, 1, 0});
  const CameraDesc& o = scene.cameras[1];
  EXPECT_EQ(o.projection, CameraDesc::Projection::Orthographic);
  EXPECT_FLOAT_EQ(o.ortho_height, 4.f);  // 2 * ymag, times the parent's scale
  EXPECT_FLOAT_EQ(o.aspect, 2.f);
  EXPECT_FLOAT_EQ(o.zfar, 20.f);
  expect_near(o.world_from_camera.vector({1, 0, 0}), {1, 0, 0});  // rigid: scale removed

  ASSERT_EQ(scene.lights.size(), 3u);
  const Light& point = scene.lights[0];
  EXPECT_EQ(point.type, Light::Type::Point);
  EXPECT_EQ(point.name, "bulb");
  expect_near(point.intensity, {1, 0.5f, 0.25f});  // 683 cd / 683 lm/W = 1 W/sr
  expect_near(point.position, {0, 5, 0});
  const Light& spot = scene.lights[1];
  EXPECT_EQ(spot.type, Light::Type::Spot);
  expect_near(spot.intensity, Rgb(2.f));
  expect_near(spot.position, {0, 3, 0});
  expect_near(spot.direction, {0, -1, 0});
  EXPECT_NEAR(spot.inner_cone_deg, 0.2f * 180.f / kPi, 1e-4f);
  EXPECT_NEAR(spot.outer_cone_deg, 0.5f * 180.f / kPi, 1e-4f);
  const Light& sun = scene.lights[2];
  EXPECT_EQ(sun.type, Light::Type::Directional);
  expect_near(sun.intensity, Rgb(2.f));  // 1366 lux / 683 = 2 W/m^2
  expect_near(sun.direction, {0, -1, 0});

  // The conversion factor is an option: 1 reads the values as radiometric.
  GltfOptions raw;
  raw.lumens_per_watt = 1.f;
  expect_near(load_gltf(file, raw).lights[2].intensity, Rgb(1366.f), 1e-2f);
}

TEST(Gltf, TextureTransformBecomesUvTransform) {
  ScratchDir dir;
  GltfBuilder b;
  write_png(dir / "t.png", 1, 1, 3, {1, 2, 3});
  b.add("images", obj({{"uri", "t.png"}}));
  b.add("textures", obj({{"source", 0}}));
  // The specification's example: the lower-left quadrant, rotated.
  Json tt = obj({{"offset", arr({0, 1})},
                 {"rotation", kPi / 2},
                 {"scale", arr({0.5, 0.5})},
                 {"texCoord", 1}});
  Json info = obj({{"index", 0}, {"extensions", obj({{"KHR_texture_transform", tt}})}});
  b.add("materials", obj({{"pbrMetallicRoughness", obj({{"baseColorTexture", info}})}}));
  b.add("nodes", obj({{"mesh", b.mesh(kTriangle, {}, 0)}}));
  b.set("extensionsUsed", arr({"KHR_texture_transform"}));
  Scene scene = load_gltf(b.write_gltf(dir, "tt", true));
  const TextureRef& ref = scene.materials.at(0).base_color_texture;
  EXPECT_EQ(ref.uv_set, 1);  // texCoord override
  auto apply = [&](float u, float v) { return ref.uv_transform * Vec3f(u, v, 1); };
  expect_near(apply(0, 0), {0, 1, 1});
  expect_near(apply(1, 0), {0, 0.5f, 1});
  expect_near(apply(1, 1), {0.5f, 0.5f, 1});
  expect_near(apply(0, 1), {0.5f, 1, 1});
}

TEST(Gltf, MirroredNodeSharesTheMeshAndKeepsFrontFaces) {
  ScratchDir dir;
  GltfBuilder b;
  int n = b.data(std::vector<float>{0, 0, 1, 0, 0, 1, 0, 0, 1}, kFloat, "VEC3");
  int mesh = b.mesh(kTriangle, {}, -1, {{"NORMAL", n}});
  b.add("nodes", obj({{"mesh", mesh}}));
  b.add("nodes", obj({{"mesh", mesh}, {"scale", arr({1, 1, -1})}}));
  Scene scene = load_gltf(b.write_gltf(dir, "mirror", true));
  ASSERT_EQ(scene.meshes.size(), 1u);
  ASSERT_EQ(scene.instances.size(), 2u);
  const Transform& t = scene.instances[1].world_from_object;
  EXPECT_TRUE(t.swaps_handedness());
  // The front (object-space counter-clockwise side, through the normal transform) agrees with
  // the transformed shading normal, so the mirrored copy is not inside out.
  const Mesh& m = scene.meshes[0];
  Vec3f ng = cross(m.positions[1] - m.positions[0], m.positions[2] - m.positions[0]);
  Vec3f front = normalize(t.normal(ng)), shading = normalize(t.normal(m.normals[0]));
  expect_near(front, shading);
  expect_near(front, {0, 0, -1});
}

TEST(Gltf, DegenerateTrianglesRemovedWithOneWarning) {
  ScratchDir dir;
  GltfBuilder b;
  std::vector<float> p = {0, 0, 0, 1, 0, 0, 0, 1, 0, 2, 0, 0};
  b.add("nodes", obj({{"mesh", b.mesh(p, {0, 1, 2, 0, 0, 1, 0, 1, 3, 2, 1, 3})}}));
  LogCapture log;
  Scene scene = load_gltf(b.write_gltf(dir, "degen", true));
  EXPECT_EQ(scene.meshes[0].triangles, (std::vector<Vec3u>{{0, 1, 2}, {2, 1, 3}}));
  ASSERT_EQ(log.count("degenerate"), 1u);
  EXPECT_EQ(log.count("removed 2 degenerate triangles"), 1u);
}

TEST(Gltf, SmoothMissingNormalsOption) {
  ScratchDir dir;
  GltfBuilder b;
  b.add("nodes", obj({{"mesh", b.mesh({0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1}, {0, 1, 2, 0, 3, 1})}}));
  GltfOptions options;
  options.smooth_missing_normals = true;
  Scene scene = load_gltf(b.write_gltf(dir, "smooth", true), options);
  const Mesh& m = scene.meshes[0];
  ASSERT_EQ(m.normals.size(), 4u);
  expect_near(m.normals[2], {0, 0, 1});
  expect_near(m.normals[3], {0, 1, 0});
  expect_near(m.normals[0], normalize(Vec3f(0, 1, 1)));  // both faces have the same area
}

TEST(Gltf, SceneSelection) {
  ScratchDir dir;
  GltfBuilder b;
  b.add("nodes", obj({{"name", "first"}, {"mesh", b.mesh(kTriangle)}}));
  b.add("nodes", obj({{"name", "second"}, {"mesh", 0}}));
  b.set("scenes", arr({obj({{"nodes", arr({0})}}), obj({{"nodes", arr({1})}})}));
  b.set("scene", 1);
  fs::path file = b.write_gltf(dir, "scenes", true);
  EXPECT_EQ(load_gltf(file).instances.at(0).name, "second");  // the default scene
  GltfOptions options;
  options.scene = 0;
  EXPECT_EQ(load_gltf(file, options).instances.at(0).name, "first");
  options.scene = 2;
  NR_EXPECT_THROW_MSG(load_gltf(file, options), InputError, "scene index 2 is out of range");
}

}  // namespace
}  // namespace nrlab
