// nrlab info SCENE: a scene's statistics.
#include <cstdio>
#include <map>

#include "core/base/format.h"
#include "core/base/json.h"
#include "core/experiment/job_kind.h"
#include "core/register.h"
#include "core/render/effects.h"
#include "core/scene/load.h"
#include "neural/register.h"
#include "scripts/cli/cli.h"

namespace nrlab::cli {

namespace {

/// The path tracer's default maximum depth, for the effects `nrlab info` reports.
constexpr int kInfoMaxDepth = 16;

Json scene_info_json(const Scene& scene) {
  SceneStats s = scene.stats();
  Json j = Json::object();
  j.set("name", scene.name);
  j.set("source", scene.source);
  j.set("triangles", static_cast<int64_t>(s.triangles));
  j.set("unique_triangles", static_cast<int64_t>(s.unique_triangles));
  j.set("vertices", static_cast<int64_t>(s.vertices));
  j.set("meshes", static_cast<int64_t>(s.meshes));
  j.set("instances", static_cast<int64_t>(s.instances));
  Json materials = Json::object();
  std::map<std::string, int64_t> by_type;
  for (const auto& m : scene.materials) by_type[to_string(m.type)]++;
  for (const auto& [t, n] : by_type) materials.set(t, n);
  j.set("materials", materials);
  j.set("textures", static_cast<int64_t>(s.textures));
  j.set("texture_megabytes", static_cast<double>(s.texture_bytes) / (1024.0 * 1024.0));
  Json lights = Json::object();
  lights.set("emissive_triangles", static_cast<int64_t>(s.emissive_triangles));
  lights.set("point", static_cast<int64_t>(s.point_lights));
  lights.set("spot", static_cast<int64_t>(s.spot_lights));
  lights.set("directional", static_cast<int64_t>(s.directional_lights));
  j.set("lights", lights);
  j.set("environment", s.environment);
  Json bounds = Json::object();
  bounds.set("min", Json(Json::Array{s.bounds.min.x, s.bounds.min.y, s.bounds.min.z}));
  bounds.set("max", Json(Json::Array{s.bounds.max.x, s.bounds.max.y, s.bounds.max.z}));
  j.set("bounds", bounds);
  Json cameras = Json::array();
  for (const auto& c : scene.cameras) cameras.push_back(c.name);
  j.set("cameras", cameras);
  // What the path tracer would simulate for this scene (with its default max_depth).
  j.set("effects", analyze_effects(scene, kInfoMaxDepth).to_json());
  return j;
}

/// Every registered component, family by family (what configs can name).
std::vector<ComponentFamily> all_components() {
  std::vector<ComponentFamily> out = core_components();
  for (ComponentFamily& f : neural::neural_components()) out.push_back(std::move(f));
  out.push_back(describe_family(job_kinds()));
  out.push_back(describe_family(commands()));
  return out;
}

int print_components(bool as_json) {
  const std::vector<ComponentFamily> families = all_components();
  if (as_json) {
    Json j = Json::object();
    for (const ComponentFamily& f : families) {
      Json entries = Json::object();
      for (const auto& [name, doc] : f.entries) entries.set(name, doc);
      j.set(f.family, entries);
    }
    std::printf("%s\n", j.dump(2).c_str());
    return 0;
  }
  for (const ComponentFamily& f : families) {
    const bool ends_in_s = !f.family.empty() && f.family.back() == 's';
    std::printf("%s%s:\n", f.family.c_str(), ends_in_s ? "es" : "s");
    size_t width = 0;
    for (const auto& e : f.entries) width = std::max(width, e.first.size());
    for (const auto& [name, doc] : f.entries)
      std::printf("  %-*s  %s\n", static_cast<int>(width), name.c_str(), doc.c_str());
  }
  return 0;
}

int run_info(const Args& args) {
  bool as_json = args.flag("json");
  args.check_options_used();
  if (args.positionals.empty() && args.overrides.empty()) return print_components(as_json);
  if (args.positionals.size() != 1 || !args.overrides.empty())
    throw ConfigError({"command line"}, "",
                      "usage: nrlab info [SCENE] [--json] (see nrlab info --help)");
  Scene scene = load_scene(args.positionals[0]);
  Json j = scene_info_json(scene);
  if (as_json) {
    std::printf("%s\n", j.dump(2).c_str());
    return 0;
  }
  SceneStats s = scene.stats();
  std::printf("scene        %s (%s)\n", scene.name.c_str(), scene.source.c_str());
  std::printf("triangles    %zu (%zu unique, %zu vertices)\n", s.triangles, s.unique_triangles,
              s.vertices);
  std::printf("meshes       %zu in %zu instances\n", s.meshes, s.instances);
  std::string mats;
  for (const auto& [t, n] : j.at("materials").as_object()) mats += format("{} {}, ", n.as_int(), t);
  if (!mats.empty()) mats.resize(mats.size() - 2);
  std::printf("materials    %zu (%s)\n", s.materials, mats.c_str());
  std::printf("textures     %zu (%.1f MB)\n", s.textures, j.at("texture_megabytes").as_number());
  std::printf("lights       %zu emissive triangles, %zu point, %zu spot, %zu directional\n",
              s.emissive_triangles, s.point_lights, s.spot_lights, s.directional_lights);
  std::printf("environment  %s\n", s.environment.c_str());
  std::printf("bounds       %s\n", s.bounds.to_string().c_str());
  std::printf("cameras      %zu\n", s.cameras);
  Effects effects = analyze_effects(scene, kInfoMaxDepth);
  std::printf("effects      %s (path tracer, max_depth %d)\n", effects.to_string().c_str(),
              kInfoMaxDepth);
  for (const auto& [name, reason] : effects.reasons) {
    const auto on = effects.enabled();
    bool enabled = std::find(on.begin(), on.end(), name) != on.end();
    std::printf("  %-3s %-17s %s\n", enabled ? "on" : "off", name.c_str(), reason.c_str());
  }
  return 0;
}

}  // namespace

void register_info_command(CommandRegistry& r) {
  r.add("info", "print a scene's statistics or the registered components", [] {
    Command c;
    c.summary = "print a scene's statistics, or every registered component";
    c.usage =
        "Usage: nrlab info [SCENE] [--json]\n\n"
        "Without SCENE: every registered component by family (integrators, samplers, methods,\n"
        "encodings, losses, optimizers, job kinds, commands) with one line each.\n"
        "SCENE is builtin:NAME, a scene file (.yaml), or a model (.gltf, .glb, .obj).\n"
        "Prints triangles, meshes and instances, materials by type, textures, lights by kind,\n"
        "the environment, the world-space bounds, the cameras, and the light-transport effects\n"
        "the path tracer would simulate (each enabled or not, and why).\n\n"
        "  --json   print the statistics as JSON\n";
    c.run = run_info;
    return c;
  });
}

}  // namespace nrlab::cli
