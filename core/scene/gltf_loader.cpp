// glTF entry points: parsing with tinygltf, the extension policy, the node hierarchy with its
// instances, cameras and punctual lights. Accessors, meshes and materials live in
// gltf_accessor.cpp, gltf_mesh.cpp and gltf_material.cpp.
#include <array>
#include <climits>
#include <cmath>
#include <optional>

#include "core/base/log.h"
#include "core/base/strings.h"
#include "core/scene/gltf_internal.h"

namespace nrlab {

namespace gltf {

void Context::warn_once(const std::string& key, const std::string& message) {
  if (warned.insert(key).second) log_warn("{}: {}", file, message);
}

void Context::check_index(int index, size_t size, const std::string& what) const {
  if (index < 0 || static_cast<size_t>(index) >= size)
    fail(format("{} index {} is out of range (the file has {})", what, index, size));
}

namespace {

// --- Extensions ----------------------------------------------------------------------------------

/// Extensions whose content is read.
const std::set<std::string> kSupportedExtensions = {
    "KHR_lights_punctual",        "KHR_materials_emissive_strength",
    "KHR_materials_transmission", "KHR_materials_ior",
    "KHR_materials_volume",       "KHR_texture_transform",
    "KHR_mesh_quantization",
};

/// Extensions nrlab knows of but does not implement; their content is ignored (or, when one is
/// required, the file is refused).
const std::set<std::string> kKnownIgnoredExtensions = {
    "KHR_materials_specular",
    "KHR_materials_clearcoat",
    "KHR_materials_sheen",
    "KHR_materials_variants",
    "KHR_materials_iridescence",
    "KHR_materials_anisotropy",
    "KHR_materials_dispersion",
    "KHR_materials_unlit",
    "KHR_materials_pbrSpecularGlossiness",
    "KHR_materials_diffuse_transmission",
    "KHR_draco_mesh_compression",
    "EXT_meshopt_compression",
    "KHR_texture_basisu",
    "EXT_texture_webp",
    "EXT_mesh_gpu_instancing",
    "KHR_animation_pointer",
    "KHR_xmp_json_ld",
    "EXT_lights_image_based",
};

void collect(std::set<std::string>& names, const tinygltf::ExtensionMap& map) {
  for (const auto& [name, value] : map) names.insert(name);
}

/// Refuses required extensions nrlab does not implement; warns once about every other
/// unsupported extension the file uses (listed in extensionsUsed or present on an object).
void check_extensions(Context& ctx) {
  const tinygltf::Model& m = ctx.model;
  for (const std::string& name : m.extensionsRequired)
    if (!kSupportedExtensions.count(name))
      ctx.fail(format("requires the glTF extension '{}', which nrlab does not support{}", name,
                      kKnownIgnoredExtensions.count(name) ? "" : " (unknown extension)"));
  std::set<std::string> names(m.extensionsUsed.begin(), m.extensionsUsed.end());
  collect(names, m.extensions);
  for (const auto& n : m.nodes) collect(names, n.extensions);
  for (const auto& t : m.textures) collect(names, t.extensions);
  for (const auto& i : m.images) collect(names, i.extensions);
  for (const auto& mesh : m.meshes)
    for (const auto& p : mesh.primitives) collect(names, p.extensions);
  for (const auto& mat : m.materials) {
    collect(names, mat.extensions);
    for (const auto* map : {&mat.pbrMetallicRoughness.baseColorTexture.extensions,
                            &mat.pbrMetallicRoughness.metallicRoughnessTexture.extensions,
                            &mat.normalTexture.extensions, &mat.emissiveTexture.extensions})
      collect(names, *map);
  }
  for (const std::string& name : names) {
    if (kSupportedExtensions.count(name)) continue;
    if (kKnownIgnoredExtensions.count(name))
      ctx.warn_once("ext:" + name,
                    format("glTF extension '{}' is not supported; it is ignored", name));
    else
      ctx.warn_once("ext:" + name, format("unknown glTF extension '{}' is ignored", name));
  }
}

// --- Node hierarchy ------------------------------------------------------------------------------

/// The node's local transform (matrix, or translation x rotation x scale); nullopt when it is
/// singular (a zero scale hides a subtree, which then holds nothing to render).
std::optional<Transform> local_transform(Context& ctx, int index) {
  const tinygltf::Node& node = ctx.model.nodes[static_cast<size_t>(index)];
  const std::string what = describe("node", index, node.name);
  try {
    Matrix4 m = Matrix4::identity();
    if (!node.matrix.empty()) {
      if (node.matrix.size() != 16) ctx.fail(what + ": matrix must have 16 numbers");
      std::array<float, 16> v;
      for (size_t i = 0; i < 16; ++i) v[i] = static_cast<float>(node.matrix[i]);
      m = Matrix4::from_columns(v);  // glTF stores matrices column-major
    } else {
      auto vec = [&](const std::vector<double>& a, size_t n, const char* key,
                     const std::vector<double>& def) {
        if (a.empty()) return def;
        if (a.size() != n) ctx.fail(format("{}: {} must have {} numbers", what, key, n));
        return a;
      };
      auto t = vec(node.translation, 3, "translation", {0, 0, 0});
      auto r = vec(node.rotation, 4, "rotation", {0, 0, 0, 1});
      auto s = vec(node.scale, 3, "scale", {1, 1, 1});
      Matrix4 tm = Transform::translate(Vec3f(Vec3d(t[0], t[1], t[2]))).matrix();
      Matrix4 rm =
          Transform::from_quaternion(Vec4f(static_cast<float>(r[0]), static_cast<float>(r[1]),
                                           static_cast<float>(r[2]), static_cast<float>(r[3])))
              .matrix();
      Matrix4 sm = Matrix4::identity();
      for (int i = 0; i < 3; ++i) sm.m[i][i] = static_cast<float>(s[static_cast<size_t>(i)]);
      m = tm * rm * sm;
    }
    if (!m.is_finite()) ctx.fail(format("{}: transform is NaN or infinite: {}", what, m));
    if (m.linear().determinant() == 0) {
      ctx.warn_once(
          format("singular:{}", index),
          format("{} has a singular (zero-scale) transform; its subtree is skipped", what));
      return std::nullopt;
    }
    return Transform(m);
  } catch (const InputError& e) {
    if (e.where().file == ctx.file) throw;
    ctx.fail(format("{}: {}", what, e.detail()));  // errors of Transform carry no file
  }
}

/// `t` without scale or shear: the rotation (Gram-Schmidt, keeping the -z viewing direction)
/// and the translation. Cameras need rigid poses.
Transform rigid_part(const Transform& t) {
  Matrix3 l = t.matrix().linear();
  Vec3f z = normalize(l.column(2));
  Vec3f x = normalize(l.column(0) - z * dot(l.column(0), z));
  Vec3f y = cross(z, x);
  Matrix4 m = Matrix4::from_linear(Matrix3::from_columns(x, y, z), t.matrix().translation());
  return Transform(m);
}

void add_camera(Context& ctx, int node_index, const Transform& world) {
  const tinygltf::Node& node = ctx.model.nodes[static_cast<size_t>(node_index)];
  const tinygltf::Camera& gc = ctx.model.cameras[static_cast<size_t>(node.camera)];
  const std::string what = describe("camera", node.camera, gc.name);
  CameraDesc c;
  c.name = !gc.name.empty()     ? gc.name
           : !node.name.empty() ? node.name
                                : format("camera{}", node.camera);
  if (world.swaps_handedness())
    ctx.warn_once(format("mirror-camera:{}", node_index),
                  what + " has a mirroring transform; the mirroring is dropped");
  c.world_from_camera = rigid_part(world);
  // Distances scale with the node's (and world_from_file's) scale along camera y.
  const float s = length(world.vector(Vec3f(0, 1, 0)));
  if (gc.type == "perspective") {
    const auto& p = gc.perspective;
    if (!(p.yfov > 0) || !(p.yfov < kPi))
      ctx.fail(format("{}: yfov {} is not in (0, pi)", what, p.yfov));
    c.projection = CameraDesc::Projection::Perspective;
    c.fov_y_deg = degrees(static_cast<float>(p.yfov));
    c.aspect = p.aspectRatio > 0 ? static_cast<float>(p.aspectRatio) : 0.f;
    if (p.znear > 0) c.znear = static_cast<float>(p.znear) * s;
    if (p.zfar > 0) c.zfar = static_cast<float>(p.zfar) * s;  // absent: infinite
  } else if (gc.type == "orthographic") {
    const auto& o = gc.orthographic;
    if (o.ymag == 0 || !std::isfinite(o.ymag)) ctx.fail(format("{}: ymag must be non-zero", what));
    c.projection = CameraDesc::Projection::Orthographic;
    c.ortho_height = 2.f * static_cast<float>(std::abs(o.ymag)) * s;  // ymag is half the height
    c.aspect = o.xmag != 0 ? static_cast<float>(std::abs(o.xmag / o.ymag)) : 0.f;
    c.znear = static_cast<float>(o.znear) * s;
    if (o.zfar > 0) c.zfar = static_cast<float>(o.zfar) * s;
  } else {
    ctx.fail(format("{}: unknown camera type '{}'", what, gc.type));
  }
  ctx.scene.cameras.push_back(std::move(c));
}

void add_light(Context& ctx, int node_index, int light_index, const Transform& world) {
  const tinygltf::Node& node = ctx.model.nodes[static_cast<size_t>(node_index)];
  ctx.check_index(light_index, ctx.model.lights.size(),
                  format("node {}: KHR_lights_punctual light", node_index));
  const tinygltf::Light& gl = ctx.model.lights[static_cast<size_t>(light_index)];
  const std::string what = describe("light", light_index, gl.name);
  Light l;
  l.name = !gl.name.empty()     ? gl.name
           : !node.name.empty() ? node.name
                                : format("light{}", light_index);
  Rgb colour(1.f);
  if (!gl.color.empty()) {
    if (gl.color.size() != 3) ctx.fail(what + ": color must have 3 numbers");
    colour = Rgb(Vec3d(gl.color[0], gl.color[1], gl.color[2]));
  }
  if (!(gl.intensity >= 0) || !std::isfinite(gl.intensity))
    ctx.fail(format("{}: intensity {} must be finite and >= 0", what, gl.intensity));
  // Candela (point, spot) or lux (directional) to W/sr or W/m^2: see GltfOptions.
  l.intensity = colour * static_cast<float>(gl.intensity / ctx.options.lumens_per_watt);
  // Lights sit at the node's origin and shine down its local -z.
  l.position = world.point(Vec3f(0.f));
  l.direction = normalize(world.vector(Vec3f(0, 0, -1)));
  const std::optional<Light::Type> type = kLightTypes.find(gl.type);
  if (!type) ctx.fail(format("{}: unknown light type '{}'", what, gl.type));
  l.type = *type;
  if (l.type == Light::Type::Spot) {
    const double inner = gl.spot.innerConeAngle, outer = gl.spot.outerConeAngle;
    // The schema wants inner < outer; Blender writes inner == outer for a zero blend.
    if (!(inner >= 0) || !(outer > 0) || !(inner <= outer) || !(outer <= kPiOver2 + 1e-6))
      ctx.fail(format(
          "{}: spot cone angles inner {} and outer {} must satisfy 0 <= inner <= outer <= pi/2",
          what, inner, outer));
    l.inner_cone_deg = degrees(static_cast<float>(inner));
    l.outer_cone_deg = degrees(static_cast<float>(outer));
  }
  if (gl.range > 0)
    ctx.warn_once(
        "light-range",
        "KHR_lights_punctual 'range' is ignored: lights fall off with the inverse square");
  ctx.scene.lights.push_back(std::move(l));
}

/// Walks the node trees under `roots`, placing meshes, cameras and lights.
void traverse(Context& ctx, const std::vector<int>& roots, const Transform& world_from_file) {
  const tinygltf::Model& m = ctx.model;
  std::vector<bool> visited(m.nodes.size(), false);
  // glTF mesh -> scene meshes (one per primitive): stored once however many nodes use it.
  std::map<int, std::vector<int>> meshes;
  std::vector<std::pair<int, Transform>> stack;
  for (auto it = roots.rbegin(); it != roots.rend(); ++it) stack.emplace_back(*it, world_from_file);
  while (!stack.empty()) {
    auto [index, parent] = stack.back();
    stack.pop_back();
    ctx.check_index(index, m.nodes.size(), "node");
    if (visited[static_cast<size_t>(index)])
      ctx.fail(format(
          "node {} is reached twice: the node hierarchy must be a set of disjoint trees", index));
    visited[static_cast<size_t>(index)] = true;
    const tinygltf::Node& node = m.nodes[static_cast<size_t>(index)];
    std::optional<Transform> local = local_transform(ctx, index);
    if (!local) continue;
    const Transform world = parent * *local;
    const std::string node_name = node.name.empty() ? format("node{}", index) : node.name;

    // Mesh instances.
    if (node.mesh >= 0) {
      ctx.check_index(node.mesh, m.meshes.size(), format("node {}: mesh", index));
      auto it = meshes.find(node.mesh);
      if (it == meshes.end()) it = meshes.emplace(node.mesh, convert_mesh(ctx, node.mesh)).first;
      for (size_t p = 0; p < it->second.size(); ++p) {
        Instance inst;
        inst.name = it->second.size() > 1 ? format("{}/{}", node_name, p) : node_name;
        inst.mesh = it->second[p];
        inst.world_from_object = world;
        ctx.scene.instances.push_back(std::move(inst));
      }
    }
    if (node.camera >= 0) {
      ctx.check_index(node.camera, m.cameras.size(), format("node {}: camera", index));
      add_camera(ctx, index, world);
    }
    if (auto it = node.extensions.find("KHR_lights_punctual"); it != node.extensions.end()) {
      const tinygltf::Value* light = member(it->second, "light");
      if (!light || !light->IsNumber())
        ctx.fail(format("node {}: KHR_lights_punctual has no light index", index));
      add_light(ctx, index, light->GetNumberAsInt(), world);
    }
    for (auto c = node.children.rbegin(); c != node.children.rend(); ++c)
      stack.emplace_back(*c, world);
  }
}

/// The root nodes to load: options.scene, the default scene, scene 0, or (a file without
/// scenes) every node that is nobody's child.
std::vector<int> scene_roots(Context& ctx, std::string* scene_name) {
  const tinygltf::Model& m = ctx.model;
  int s = ctx.options.scene >= 0 ? ctx.options.scene : (m.defaultScene >= 0 ? m.defaultScene : 0);
  if (!m.scenes.empty() || ctx.options.scene >= 0 || m.defaultScene >= 0) {
    ctx.check_index(s, m.scenes.size(), "scene");
    *scene_name = m.scenes[static_cast<size_t>(s)].name;
    return m.scenes[static_cast<size_t>(s)].nodes;
  }
  std::vector<bool> is_child(m.nodes.size(), false);
  for (const auto& n : m.nodes)
    for (int c : n.children)
      if (c >= 0 && static_cast<size_t>(c) < m.nodes.size())
        is_child[static_cast<size_t>(c)] = true;
  std::vector<int> roots;
  for (size_t i = 0; i < m.nodes.size(); ++i)
    if (!is_child[i]) roots.push_back(static_cast<int>(i));
  return roots;
}

/// Parses the file with tinygltf; GLB is recognised by its magic bytes.
tinygltf::Model parse(const fs::path& file, std::string* warnings) {
  const std::string bytes = read_file(file);
  if (bytes.size() > UINT_MAX)
    throw InputError(file.string(), "files over 4 GiB are not supported");
  tinygltf::TinyGLTF loader;
  loader.SetPreserveImageChannels(true);
  tinygltf::Model model;
  std::string err;
  const std::string base_dir = file.parent_path().string();
  const auto n = static_cast<unsigned int>(bytes.size());
  bool ok;
  if (bytes.size() >= 4 && bytes.compare(0, 4, "glTF") == 0)
    ok = loader.LoadBinaryFromMemory(
        &model, &err, warnings, reinterpret_cast<const unsigned char*>(bytes.data()), n, base_dir);
  else
    ok = loader.LoadASCIIFromString(&model, &err, warnings, bytes.data(), n, base_dir);
  if (!ok)
    throw InputError(file.string(),
                     "cannot load glTF: " + std::string(trim(err.empty() ? *warnings : err)));
  return model;
}

}  // namespace

}  // namespace gltf

void append_gltf(Scene& scene, const fs::path& file, const Transform& world_from_file,
                 const GltfOptions& options) {
  if (!(options.lumens_per_watt > 0) || !std::isfinite(options.lumens_per_watt))
    throw ConfigError({}, "lumens_per_watt",
                      format("must be positive, got {}", options.lumens_per_watt));
  std::string tiny_warnings;
  const tinygltf::Model model = gltf::parse(file, &tiny_warnings);
  // The file and the external files tinygltf read for it (buffers, images).
  scene.add_file(file);
  auto add_external = [&](const std::string& uri) {
    if (!uri.empty() && uri.rfind("data:", 0) != 0) scene.add_file(resolve_relative(uri, file));
  };
  for (const tinygltf::Buffer& b : model.buffers) add_external(b.uri);
  for (const tinygltf::Image& im : model.images) add_external(im.uri);
  gltf::Context ctx{
      model, file.string(), options, scene, std::string(trim(tiny_warnings)), {}, -1, {}, {}, {}};
  for (const std::string& line : split(ctx.tinygltf_warnings, '\n'))
    if (!trim(line).empty()) log_warn("{}: tinygltf: {}", ctx.file, trim(line));

  // Roll back to these sizes if anything below throws, so `scene` is unchanged.
  const size_t n_meshes = scene.meshes.size(), n_instances = scene.instances.size(),
               n_materials = scene.materials.size(), n_textures = scene.textures.size(),
               n_lights = scene.lights.size(), n_cameras = scene.cameras.size();
  try {
    gltf::check_extensions(ctx);
    if (model.meshes.empty()) ctx.fail("the file contains no meshes");
    std::string scene_name;
    std::vector<int> roots = gltf::scene_roots(ctx, &scene_name);
    gltf::traverse(ctx, roots, world_from_file);
    if (scene.instances.size() == n_instances)
      ctx.fail(format("no node of scene '{}' places a mesh with triangles", scene_name));
  } catch (...) {
    auto truncate = [](auto& v, size_t n) {
      v.erase(v.begin() + static_cast<std::ptrdiff_t>(n), v.end());
    };
    truncate(scene.meshes, n_meshes);
    truncate(scene.instances, n_instances);
    truncate(scene.materials, n_materials);
    truncate(scene.textures, n_textures);
    truncate(scene.lights, n_lights);
    truncate(scene.cameras, n_cameras);
    throw;
  }
  log_debug("{}: {} meshes, {} instances, {} materials, {} textures, {} lights, {} cameras",
            ctx.file, scene.meshes.size() - n_meshes, scene.instances.size() - n_instances,
            scene.materials.size() - n_materials, scene.textures.size() - n_textures,
            scene.lights.size() - n_lights, scene.cameras.size() - n_cameras);
}

Scene load_gltf(const fs::path& file, const GltfOptions& options) {
  Scene scene;
  scene.name = file.stem().string();
  scene.source = file.string();
  append_gltf(scene, file, Transform(), options);
  scene.validate();
  return scene;
}

}  // namespace nrlab
