// YAML scene files, built-in scenes and the load_scene() dispatch.
#include <cmath>
#include <map>

#include "core/base/format.h"
#include "core/base/fs.h"
#include "core/base/log.h"
#include "core/base/strings.h"
#include "core/image/image_io.h"
#include "core/scene/gltf_loader.h"
#include "core/scene/load.h"
#include "core/scene/obj_loader.h"
#include "core/scene/primitives.h"
#include "core/scene/scene_config.h"
#include "core/scene/shapes.h"

namespace nrlab {

namespace detail {
// Generated from configs/scenes/builtin/*.yaml by cmake/EmbedFiles.cmake.
const std::vector<std::pair<std::string_view, std::string_view>>& builtin_scene_sources();
}  // namespace detail

using detail::get_color;
using detail::get_in_range;

std::vector<std::string> builtin_scene_names() {
  std::vector<std::string> names;
  for (const auto& [name, text] : detail::builtin_scene_sources()) names.emplace_back(name);
  std::sort(names.begin(), names.end());
  return names;
}

std::string_view builtin_scene_source(const std::string& name) {
  for (const auto& [n, text] : detail::builtin_scene_sources())
    if (n == name) return text;
  throw InputError("builtin:" + name, format("unknown built-in scene{}; known: {}",
                                             did_you_mean(name, builtin_scene_names()),
                                             join(builtin_scene_names(), ", ")));
}

// --- Transforms and cameras ---------------------------------------------------------------------

namespace {

Transform parse_transform_step(const Config& c) {
  Transform t;
  // Applied as translate * rotate * scale * matrix (scale first, like glTF's TRS).
  if (c.has("matrix")) {
    auto v = c.get<std::array<float, 16>>("matrix", {});
    Matrix4 m = Matrix4::from_rows(v);
    if (!m.inverse()) c.fail("matrix", "matrix is singular");
    t = Transform(m);
  }
  if (c.has("scale")) {
    Config s = c.node("scale");
    Vec3f sv = s.is_sequence() ? s.as<Vec3f>() : Vec3f(s.as<float>());
    if (sv.x == 0 || sv.y == 0 || sv.z == 0 || !is_finite(sv))
      c.fail("scale", "scale must be finite and non-zero");
    t = Transform::scale(sv) * t;
  }
  if (c.has("rotate")) {
    Config r = c.child("rotate");
    Vec3f axis = r.require<Vec3f>("axis");
    float deg = r.require<float>("degrees");
    if (length(axis) == 0 || !is_finite(axis))
      r.fail("axis", "rotation axis must be a non-zero vector");
    t = Transform::rotate(deg, axis) * t;
  }
  if (c.has("translate")) t = Transform::translate(c.require<Vec3f>("translate")) * t;
  return t;
}

}  // namespace

Transform parse_transform(const Config& node) {
  if (node.is_map()) return parse_transform_step(node);
  if (!node.is_sequence()) node.fail("expected a transform map or a list of transform steps");
  Transform t;
  for (const Config& step : node.items()) {
    if (!step.is_map() || step.keys().size() != 1)
      step.fail(
          "each transform step is a map with exactly one of: translate, rotate, scale, matrix");
    t = parse_transform_step(step) * t;
  }
  return t;
}

CameraDesc parse_camera(const Config& c) {
  CameraDesc cam;
  cam.name = c.get<std::string>("name", "camera");
  std::string type = c.get_choice("type", "perspective", {"perspective", "orthographic"});
  cam.projection = type == "perspective" ? CameraDesc::Projection::Perspective
                                         : CameraDesc::Projection::Orthographic;
  if (c.has("matrix")) {
    // world_from_camera, row-major, in the convention the user states.
    Matrix4 m = Matrix4::from_rows(c.get<std::array<float, 16>>("matrix", {}));
    if (!m.inverse()) c.fail("matrix", "camera matrix is singular");
    std::string convention = c.get_choice("convention", "opengl", {"opengl", "opencv"});
    Transform t(m);
    if (convention == "opencv") {
      Matrix4 flip = Matrix4::identity();
      flip.m[1][1] = flip.m[2][2] = -1.f;
      t = t * Transform(flip, flip);
    }
    cam.world_from_camera = t;
  } else {
    Vec3f position = c.get<Vec3f>("position", {0, 0, 5});
    Vec3f look_at = c.get<Vec3f>("look_at", {0, 0, 0});
    Vec3f up = c.get<Vec3f>("up", {0, 1, 0});
    try {
      cam.world_from_camera = Transform::look_at(position, look_at, up);
    } catch (const InputError& e) {
      c.fail("look_at", e.detail());
    }
  }
  if (cam.projection == CameraDesc::Projection::Perspective) {
    cam.fov_y_deg = c.get<float>("fov", 40.f);
    if (!(cam.fov_y_deg > 0 && cam.fov_y_deg < 180))
      c.fail("fov", "vertical field of view must be in (0, 180) degrees");
  } else {
    cam.ortho_height = c.get<float>("height", 2.f);
    if (!(cam.ortho_height > 0) || !std::isfinite(cam.ortho_height))
      c.fail("height", "must be positive");
  }
  cam.znear = c.get<float>("near", 1e-4f);
  if (!(cam.znear >= 0) || !std::isfinite(cam.znear))
    c.fail("near", "must be finite and non-negative");
  return cam;
}

// --- Objects
// --------------------------------------------------------------------------------------

namespace {

struct ObjectRecord {
  std::vector<int> meshes;            // meshes placed by this object (for `instance`)
  std::vector<Transform> transforms;  // each mesh's placement relative to the object's transform
};

int resolve_material(const Config& o, Scene& scene, const detail::SceneNames& names) {
  if (!o.has("material"))
    o.fail("material", "every object needs a material (a name from `materials`, or a map)");
  Config mc = o.node("material");
  if (mc.is_map()) {
    scene.materials.push_back(detail::parse_material(mc, names));
    if (scene.materials.back().name.empty()) scene.materials.back().name = o.path() + ".material";
    return static_cast<int>(scene.materials.size() - 1);
  }
  std::string name = mc.as<std::string>();
  auto it = names.materials.find(name);
  if (it == names.materials.end()) {
    std::vector<std::string> known;
    for (const auto& [n, i] : names.materials) known.push_back(n);
    o.fail("material", format("unknown material '{}'{}; known: {}", name, did_you_mean(name, known),
                              join(known, ", ")));
  }
  return it->second;
}

void parse_objects(const Config& root, Scene& scene, const detail::SceneNames& names) {
  std::map<std::string, ObjectRecord> records;
  // The registered shapes (sphere, box, ...), plus model files and instances.
  std::vector<std::string> kTypes = shape_registry().names();
  kTypes.insert(kTypes.end(), {"mesh", "instance"});
  int index = 0;
  for (const Config& o : root.sequence("objects")) {
    if (!o.is_map()) o.fail("an object must be a map of keys");
    std::string type = o.get_choice("type", "", kTypes);
    if (type.empty()) o.fail("type", "every object needs a type");
    std::string name = o.get<std::string>("name", format("{}{}", type, index++));
    if (records.count(name)) o.fail("name", format("object '{}' is defined twice", name));
    Transform world_from_object =
        o.has("transform") ? parse_transform(o.node("transform")) : Transform();

    ObjectRecord rec;
    if (type == "instance") {
      // Another placement of an earlier object's meshes (stored once, instanced in Embree).
      std::string of = o.require<std::string>("of");
      auto it = records.find(of);
      if (it == records.end()) o.fail("of", format("no earlier object is called '{}'", of));
      for (size_t m = 0; m < it->second.meshes.size(); ++m)
        scene.instances.push_back(
            {name, it->second.meshes[m], world_from_object * it->second.transforms[m]});
      rec = it->second;
    } else if (type == "mesh") {
      // A model file: its meshes, materials, lights and cameras are appended, placed by
      // `transform`; `material` replaces every material of the file.
      fs::path file = o.require_path("file");
      bool smooth = o.get<bool>("smooth_normals", false);
      size_t first_mesh = scene.meshes.size(), first_instance = scene.instances.size();
      if (ends_with_ci(file.string(), ".obj")) {
        ObjOptions opt;
        opt.smooth_missing_normals = smooth;
        append_obj(scene, file, world_from_object, opt);
      } else if (ends_with_ci(file.string(), ".gltf") || ends_with_ci(file.string(), ".glb")) {
        GltfOptions opt;
        opt.smooth_missing_normals = smooth;
        opt.lumens_per_watt = o.get<float>("lumens_per_watt", opt.lumens_per_watt);
        if (!(opt.lumens_per_watt > 0)) o.fail("lumens_per_watt", "must be positive");
        append_gltf(scene, file, world_from_object, opt);
      } else {
        o.fail("file", "mesh files must be .gltf, .glb or .obj");
      }
      if (o.has("material")) {
        int material = resolve_material(o, scene, names);
        for (size_t m = first_mesh; m < scene.meshes.size(); ++m)
          scene.meshes[m].material = material;
      }
      if (o.get<bool>("flip_normals", false))
        for (size_t m = first_mesh; m < scene.meshes.size(); ++m) flip_faces(scene.meshes[m]);
      for (size_t i = first_instance; i < scene.instances.size(); ++i) {
        rec.meshes.push_back(scene.instances[i].mesh);
        rec.transforms.push_back(world_from_object.inverse() *
                                 scene.instances[i].world_from_object);
      }
    } else {
      Mesh mesh = shape_registry().get(type).factory(o);
      mesh.name = name;
      mesh.material = resolve_material(o, scene, names);
      if (o.get<bool>("flip_normals", false)) flip_faces(mesh);
      scene.meshes.push_back(std::move(mesh));
      int mesh_index = static_cast<int>(scene.meshes.size() - 1);
      scene.instances.push_back({name, mesh_index, world_from_object});
      rec.meshes.push_back(mesh_index);
      rec.transforms.emplace_back();
    }
    records[name] = rec;
  }
}

// --- Lights and environment
// -------------------------------------------------------------------------

Rgb get_intensity(const Config& l, const char* power_key, float power_to_intensity) {
  // Either an explicit radiometric value, or a power/colour pair converted to it.
  if (l.has(power_key)) {
    float power = get_in_range(l, power_key, 0.f, 0.f, 1e30f);
    Rgb color = get_color(l, "color", Rgb(1.f));
    if (l.has("intensity"))
      l.fail("intensity", format("give either `intensity` or `{}`, not both", power_key));
    return color * (power * power_to_intensity);
  }
  return get_color(l, "intensity", Rgb(1.f));
}

Vec3f get_direction(const Config& l, const Vec3f& position, bool has_position) {
  if (has_position && l.has("look_at")) {
    Vec3f target = l.require<Vec3f>("look_at");
    Vec3f d = target - position;
    if (length(d) == 0) l.fail("look_at", "look_at equals the light's position");
    return normalize(d);
  }
  Vec3f d = l.get<Vec3f>("direction", {0, -1, 0});
  if (length(d) == 0 || !is_finite(d)) l.fail("direction", "must be a non-zero vector");
  return normalize(d);
}

void parse_lights(const Config& root, Scene& scene) {
  int index = 0;
  for (const Config& l : root.sequence("lights")) {
    if (!l.is_map()) l.fail("a light must be a map of keys");
    Light light;
    if (!l.has("type")) l.fail("type", "every light needs a type: point, spot or directional");
    light.type = read_enum(l, "type", Light::Type::Point, kLightTypes);
    light.name = l.get<std::string>("name", format("{}{}", to_string(light.type), index++));
    if (light.type == Light::Type::Point) {
      light.position = l.require<Vec3f>("position");
      light.intensity = get_intensity(l, "power", kInv4Pi);  // isotropic: I = P / (4 pi)
    } else if (light.type == Light::Type::Spot) {
      light.position = l.require<Vec3f>("position");
      light.direction = get_direction(l, light.position, true);
      light.outer_cone_deg = get_in_range(l, "outer_angle", 30.f, 0.01f, 90.f);
      light.inner_cone_deg = get_in_range(l, "inner_angle", 0.f, 0.f, light.outer_cone_deg);
      // Power of a spot light is quoted for its full cone, as pbrt does: I = P / (2 pi (1 - cos
      // outer)).
      float solid_angle = 2 * kPi * (1 - std::cos(radians(light.outer_cone_deg)));
      light.intensity = get_intensity(l, "power", 1.f / solid_angle);
    } else {
      light.direction = get_direction(l, {}, false);
      light.intensity = get_color(l, "irradiance", Rgb(1.f));
    }
    scene.lights.push_back(light);
  }
}

void parse_environment(const Config& root, Scene& scene) {
  if (!root.has("environment")) return;
  Config e = root.child("environment");
  std::string type = e.get_choice("type", "constant", {"none", "constant", "image"});
  if (type == "constant") {
    scene.environment.type = Environment::Type::Constant;
    scene.environment.radiance = get_color(e, "radiance", Rgb(1.f));
  } else if (type == "image") {
    // An equirectangular (latitude-longitude) map; see Environment in scene.h for the mapping.
    fs::path file = e.require_path("file");
    scene.add_file(file);
    Image img = read_image(file);
    if (!img.all_finite())
      throw InputError(file.string(), "environment map contains NaN or infinite values");
    for (float v : img.values())
      if (v < 0) throw InputError(file.string(), "environment map contains negative values");
    scene.environment.type = Environment::Type::Image;
    scene.environment.image = std::make_shared<Image>(img.with_channels(3));
    scene.environment.file = file.string();
    scene.environment.radiance = Rgb(get_in_range(e, "scale", 1.f, 0.f, 1e30f));
    scene.environment.world_from_env = Transform::rotate(e.get<float>("rotation", 0.f), {0, 1, 0});
  }
}

}  // namespace

// --- Entry points --------------------------------------------------------------------------------

Scene load_scene(const Config& root, const std::string& source) {
  Scene scene;
  scene.source = source;
  scene.name = root.get<std::string>("name", fs::path(source).stem().string());
  detail::SceneNames names;
  // Order matters: textures are referenced by materials, materials by objects.
  detail::parse_textures(root, scene, names);
  detail::parse_materials(root, scene, names);
  parse_objects(root, scene, names);
  parse_lights(root, scene);
  parse_environment(root, scene);
  if (root.has("camera")) scene.cameras.push_back(parse_camera(root.child("camera")));
  root.check_unused();
  scene.validate();
  return scene;
}

Scene load_scene(const std::string& spec) {
  if (spec.rfind("builtin:", 0) == 0) {
    std::string name = spec.substr(8);
    Config cfg = Config::parse(builtin_scene_source(name), spec, "scene");
    return load_scene(cfg, spec);
  }
  fs::path path(spec);
  if (ends_with_ci(spec, ".yaml") || ends_with_ci(spec, ".yml")) {
    Config cfg = Config::load(path, "scene");
    Scene scene = load_scene(cfg, spec);
    // The scene file and its parents first, then what they referenced (already listed).
    std::vector<std::string> referenced = std::move(scene.files);
    scene.files.clear();
    scene.add_file(path);
    for (const std::string& p : cfg.parent_files()) scene.add_file(p);
    for (const std::string& p : referenced) scene.add_file(p);
    return scene;
  }
  if (ends_with_ci(spec, ".gltf") || ends_with_ci(spec, ".glb")) return load_gltf(path);
  if (ends_with_ci(spec, ".obj")) return load_obj(path);
  require_file(path, "scene file");
  throw InputError(
      spec, "unsupported scene format (expected builtin:NAME, .yaml, .yml, .gltf, .glb or .obj)");
}

}  // namespace nrlab
