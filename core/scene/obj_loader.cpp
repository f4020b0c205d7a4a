// Wavefront OBJ geometry: statements, faces, per-(group, material) meshes. MTL parsing and
// textures are in obj_mtl.cpp.
#include "core/scene/obj_loader.h"

#include <algorithm>
#include <set>
#include <unordered_map>

#include "core/base/format.h"
#include "core/base/log.h"
#include "core/base/strings.h"
#include "core/scene/mesh_util.h"
#include "core/scene/obj_internal.h"

namespace nrlab {

namespace {

/// A (v, vt, vn) triple of 0-based indices (-1 = absent): one distinct mesh vertex.
struct VertexKey {
  long v, vt, vn;
  bool operator==(const VertexKey& o) const { return v == o.v && vt == o.vt && vn == o.vn; }
};

struct VertexKeyHash {
  size_t operator()(const VertexKey& k) const {
    uint64_t h = static_cast<uint64_t>(k.v) * 0x9E3779B97F4A7C15ull;
    h ^= static_cast<uint64_t>(k.vt + 1) + 0x7F4A7C159E3779B9ull + (h << 6) + (h >> 2);
    h ^= static_cast<uint64_t>(k.vn + 1) * 0xC2B2AE3D27D4EB4Full + (h << 6) + (h >> 2);
    return static_cast<size_t>(h);
  }
};

/// A mesh being built, with the per-vertex attributes gathered so far.
struct MeshBuilder {
  Mesh mesh;
  std::vector<Vec2f> uvs;
  std::vector<Vec3f> normals;
  std::vector<bool> has_uv, has_normal;
  std::unordered_map<VertexKey, uint32_t, VertexKeyHash> vertex_of;
};

class ObjParser {
 public:
  ObjParser(Scene& scene, const fs::path& file, const ObjOptions& options)
      : m_scene(scene), m_file(file), m_options(options) {}

  /// Parses the whole file and appends its meshes, materials and textures.
  void run(const Transform& world_from_file);

 private:
  void face(const std::vector<std::string_view>& t, const SourceLocation& at);
  /// 0-based index of an OBJ index token (1-based or negative relative to `count`).
  long resolve(std::string_view s, size_t count, const char* what, const SourceLocation& at) const;
  MeshBuilder& current_builder();
  int material_index(const std::string& name);
  Mesh finish(MeshBuilder& b);

  Scene& m_scene;
  fs::path m_file;
  const ObjOptions& m_options;
  std::vector<Vec3f> m_v;
  std::vector<Vec2f> m_vt;
  std::vector<Vec3f> m_vn;
  std::string m_object, m_group, m_material;
  SourceLocation m_material_where;
  std::vector<MeshBuilder> m_builders;
  std::map<std::string, size_t> m_builder_of;  ///< "object\x1fgroup\x1fmaterial" -> builder
  std::map<std::string, obj::MtlMaterial> m_mtl;
  std::map<std::string, int> m_materials;  ///< usemtl name -> scene material
  std::map<std::string, int> m_textures;   ///< texture file -> scene texture
};

long ObjParser::resolve(std::string_view s, size_t count, const char* what,
                        const SourceLocation& at) const {
  long i = obj::parse_int(s, at);
  long n = static_cast<long>(count);
  if (i > 0 && i <= n) return i - 1;
  if (i < 0 && -i <= n) return n + i;  // relative: -1 is the latest
  throw InputError(at, format("{} index {} is out of range ({} defined so far)", what, i, count));
}

MeshBuilder& ObjParser::current_builder() {
  const std::string key = m_object + '\x1f' + m_group + '\x1f' + m_material;
  auto it = m_builder_of.find(key);
  if (it != m_builder_of.end()) return m_builders[it->second];
  MeshBuilder b;
  std::string base = !m_group.empty()    ? m_group
                     : !m_object.empty() ? m_object
                                         : m_file.stem().string();
  if (!m_object.empty() && !m_group.empty() && m_group != m_object) base = m_object + "/" + m_group;
  b.mesh.name = m_material.empty() ? base : base + "/" + m_material;
  // Resolve the material now, so an undefined name is reported at its usemtl line.
  b.mesh.material = material_index(m_material);
  m_builder_of[key] = m_builders.size();
  m_builders.push_back(std::move(b));
  return m_builders.back();
}

int ObjParser::material_index(const std::string& name) {
  if (auto it = m_materials.find(name); it != m_materials.end()) return it->second;
  Material m;
  if (name.empty()) {
    m.name = "obj_default";  // grey Lambertian
    m.double_sided = true;
  } else {
    auto it = m_mtl.find(name);
    if (it == m_mtl.end())
      throw InputError(m_material_where,
                       format("material '{}' is not defined by any mtllib read so far", name));
    m = it->second.material;
    if (!it->second.map_kd.empty()) {
      // Textures are shared by every material naming the same file.
      const std::string path = it->second.map_kd.string();
      auto t = m_textures.find(path);
      if (t == m_textures.end()) {
        m_scene.textures.push_back(
            obj::load_texture_file(it->second.map_kd, true, it->second.map_kd_where));
        m_scene.add_file(it->second.map_kd);
        t = m_textures.emplace(path, static_cast<int>(m_scene.textures.size()) - 1).first;
      }
      m.base_color_texture.texture = t->second;
    }
  }
  m_scene.materials.push_back(std::move(m));
  return m_materials[name] = static_cast<int>(m_scene.materials.size()) - 1;
}

void ObjParser::face(const std::vector<std::string_view>& t, const SourceLocation& at) {
  if (t.size() < 4)
    throw InputError(at, format("a face needs at least 3 vertices, got {}", t.size() - 1));
  MeshBuilder& b = current_builder();
  std::vector<uint32_t> corners;
  corners.reserve(t.size() - 1);
  for (size_t k = 1; k < t.size(); ++k) {
    // "v", "v/vt", "v//vn" or "v/vt/vn".
    std::vector<std::string> parts = split(t[k], '/');
    if (parts.empty() || parts.size() > 3 || parts[0].empty())
      throw InputError(at, format("malformed face vertex '{}'", t[k]));
    long v = resolve(parts[0], m_v.size(), "vertex", at);
    long vt = parts.size() > 1 && !parts[1].empty()
                  ? resolve(parts[1], m_vt.size(), "texture coordinate", at)
                  : -1;
    long vn =
        parts.size() > 2 && !parts[2].empty() ? resolve(parts[2], m_vn.size(), "normal", at) : -1;
    const VertexKey key{v, vt, vn};
    auto it = b.vertex_of.find(key);
    if (it == b.vertex_of.end()) {
      it = b.vertex_of.emplace(key, static_cast<uint32_t>(b.mesh.positions.size())).first;
      b.mesh.positions.push_back(m_v[static_cast<size_t>(v)]);
      // OBJ's texture origin is bottom-left; nrlab's (glTF's) is top-left.
      b.uvs.push_back(
          vt >= 0 ? Vec2f(m_vt[static_cast<size_t>(vt)].x, 1.f - m_vt[static_cast<size_t>(vt)].y)
                  : Vec2f(0.f));
      b.normals.push_back(vn >= 0 ? m_vn[static_cast<size_t>(vn)] : Vec3f(0.f));
      b.has_uv.push_back(vt >= 0);
      b.has_normal.push_back(vn >= 0);
    }
    corners.push_back(it->second);
  }
  // Fan triangulation (exact for convex polygons, which OBJ faces should be).
  for (size_t k = 1; k + 1 < corners.size(); ++k)
    b.mesh.triangles.push_back({corners[0], corners[k], corners[k + 1]});
}

Mesh ObjParser::finish(MeshBuilder& b) {
  Mesh& mesh = b.mesh;
  const size_t nv = mesh.positions.size();
  const size_t n_uv = static_cast<size_t>(std::count(b.has_uv.begin(), b.has_uv.end(), true));
  const size_t n_normal =
      static_cast<size_t>(std::count(b.has_normal.begin(), b.has_normal.end(), true));
  if (n_uv > 0) mesh.uvs = std::move(b.uvs);  // vertices without vt keep (0, 0)
  if (n_normal > 0) {
    mesh.normals = std::move(b.normals);
    for (Vec3f& n : mesh.normals)
      if (length_squared(n) > 0) n = normalize(n);
    if (n_normal < nv) {
      // Some faces lacked vn: their vertices get area-weighted normals.
      std::vector<Vec3f> smooth = compute_vertex_normals(mesh);
      for (size_t i = 0; i < nv; ++i)
        if (!b.has_normal[i] || length_squared(mesh.normals[i]) == 0) mesh.normals[i] = smooth[i];
    } else {
      for (Vec3f& n : mesh.normals)
        if (length_squared(n) == 0) n = Vec3f(0, 0, 1);  // "vn 0 0 0": keep it finite
    }
  }
  return std::move(mesh);
}

void ObjParser::run(const Transform& world_from_file) {
  const std::string text = read_file(m_file);
  m_scene.add_file(m_file);
  std::set<std::string> warned;
  obj::for_each_statement(text, [&](std::string_view line, const std::vector<std::string_view>& t,
                                    int line_no) {
    const SourceLocation at{m_file.string(), line_no};
    auto rest = [&] {
      return t.size() < 2
                 ? std::string()
                 : std::string(trim(line.substr(static_cast<size_t>(t[1].data() - line.data()))));
    };

    if (t[0] == "v") {
      if (t.size() < 4) throw InputError(at, "a vertex needs 3 coordinates");
      m_v.push_back(
          {obj::parse_float(t[1], at), obj::parse_float(t[2], at), obj::parse_float(t[3], at)});
    } else if (t[0] == "vt") {
      if (t.size() < 2) throw InputError(at, "a texture coordinate needs at least 1 number");
      m_vt.push_back({obj::parse_float(t[1], at), t.size() > 2 ? obj::parse_float(t[2], at) : 0.f});
    } else if (t[0] == "vn") {
      if (t.size() != 4) throw InputError(at, "a normal needs 3 coordinates");
      m_vn.push_back(
          {obj::parse_float(t[1], at), obj::parse_float(t[2], at), obj::parse_float(t[3], at)});
    } else if (t[0] == "f") {
      face(t, at);
    } else if (t[0] == "o") {
      m_object = rest();
      m_group.clear();
    } else if (t[0] == "g") {
      m_group = rest();
    } else if (t[0] == "usemtl") {
      m_material = rest();
      m_material_where = at;
    } else if (t[0] == "mtllib") {
      // Names are separated by spaces; a single name may contain spaces when no file of the
      // separate names exists.
      fs::path whole = resolve_relative(rest(), m_file);
      std::error_code ec;
      if (t.size() > 2 && !fs::is_regular_file(whole, ec)) {
        for (size_t k = 1; k < t.size(); ++k) {
          const fs::path mtl = resolve_relative(std::string(t[k]), m_file);
          obj::read_mtl(mtl, at, m_mtl);
          m_scene.add_file(mtl);
        }
      } else {
        obj::read_mtl(whole, at, m_mtl);
        m_scene.add_file(whole);
      }
    } else if (t[0] == "s") {
      // Smoothing groups: nrlab uses the file's vn (or flat / smooth_missing_normals).
    } else if (warned.insert(std::string(t[0])).second) {
      log_warn("{}: OBJ statement '{}' is not supported and is ignored", at.to_string(), t[0]);
    }
  });

  // Meshes with their instances.
  size_t n_added = 0;
  for (MeshBuilder& b : m_builders) {
    Mesh mesh = finish(b);
    validate_mesh(mesh, m_file.string());
    remove_degenerate_triangles(mesh, m_file.string());
    if (mesh.triangles.empty()) continue;
    if (mesh.normals.empty() && m_options.smooth_missing_normals)
      mesh.normals = compute_vertex_normals(mesh);
    Instance inst;
    inst.name = mesh.name;
    inst.mesh = static_cast<int>(m_scene.meshes.size());
    inst.world_from_object = world_from_file;
    m_scene.meshes.push_back(std::move(mesh));
    m_scene.instances.push_back(std::move(inst));
    ++n_added;
  }
  if (n_added == 0) throw InputError(m_file.string(), "the file has no faces with area");
}

}  // namespace

void append_obj(Scene& scene, const fs::path& file, const Transform& world_from_file,
                const ObjOptions& options) {
  require_file(file, "OBJ file");
  // Roll back to these sizes if parsing throws, so `scene` is unchanged.
  const size_t n_meshes = scene.meshes.size(), n_instances = scene.instances.size(),
               n_materials = scene.materials.size(), n_textures = scene.textures.size();
  try {
    ObjParser(scene, file, options).run(world_from_file);
  } catch (...) {
    auto truncate = [](auto& v, size_t n) {
      v.erase(v.begin() + static_cast<std::ptrdiff_t>(n), v.end());
    };
    truncate(scene.meshes, n_meshes);
    truncate(scene.instances, n_instances);
    truncate(scene.materials, n_materials);
    truncate(scene.textures, n_textures);
    throw;
  }
}

Scene load_obj(const fs::path& file, const ObjOptions& options) {
  Scene scene;
  scene.name = file.stem().string();
  scene.source = file.string();
  append_obj(scene, file, Transform(), options);
  scene.validate();
  return scene;
}

}  // namespace nrlab
