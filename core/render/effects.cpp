#include "core/render/effects.h"

#include <algorithm>

#include "core/base/error.h"
#include "core/base/format.h"
#include "core/base/strings.h"
#include "core/scene/scene.h"

namespace nrlab {

namespace {

/// Roughness below which a microfacet lobe is a delta lobe (matches the BSDFs' threshold:
/// perceptual roughness r gives alpha = r^2, and alpha < 1e-3 is treated as smooth).
constexpr float kSmoothRoughness = 0.0316f;

bool* field(Effects& e, const std::string& name) {
  if (name == "area_lights") return &e.area_lights;
  if (name == "delta_lights") return &e.delta_lights;
  if (name == "environment") return &e.environment;
  if (name == "diffuse") return &e.diffuse;
  if (name == "glossy") return &e.glossy;
  if (name == "specular") return &e.specular;
  if (name == "refraction") return &e.refraction;
  if (name == "indirect") return &e.indirect;
  if (name == "caustics") return &e.caustics;
  if (name == "visible_emitters") return &e.visible_emitters;
  if (name == "textures") return &e.textures;
  return nullptr;
}

}  // namespace

const std::vector<std::string>& effect_names() {
  static const std::vector<std::string> names = {
      "area_lights", "delta_lights", "environment", "diffuse",          "glossy",  "specular",
      "refraction",  "indirect",     "caustics",    "visible_emitters", "textures"};
  return names;
}

uint32_t Effects::specialization_bits() const {
  return (area_lights ? 1u : 0u) | (delta_lights ? 2u : 0u) | (environment ? 4u : 0u) |
         (specular ? 8u : 0u) | (refraction ? 16u : 0u);
}

std::vector<std::string> Effects::enabled() const {
  std::vector<std::string> out;
  Effects copy = *this;
  for (const auto& n : effect_names())
    if (*field(copy, n)) out.push_back(n);
  return out;
}

Json Effects::to_json() const {
  Json j = Json::object();
  Json on = Json::array();
  for (const auto& n : enabled()) on.push_back(n);
  j.set("enabled", on);
  Json why = Json::object();
  for (const auto& [n, r] : reasons) why.set(n, r);
  j.set("reasons", why);
  return j;
}

std::string Effects::to_string() const {
  return join(enabled(), ", ");
}

Effects analyze_effects(const Scene& scene, int max_depth) {
  Effects e;
  auto note = [&](const std::string& name, bool on, const std::string& why) {
    *field(e, name) = on;
    e.reasons.emplace_back(name, why);
  };

  // Which materials are used by some instance (unused materials must not switch code on).
  std::vector<bool> used(scene.materials.size(), false);
  size_t emissive_triangles = 0;
  for (const auto& inst : scene.instances) {
    const Mesh& m = scene.meshes[static_cast<size_t>(inst.mesh)];
    if (m.material < 0) continue;
    used[static_cast<size_t>(m.material)] = true;
    if (scene.materials[static_cast<size_t>(m.material)].is_emissive())
      emissive_triangles += m.triangles.size();
  }
  std::vector<std::string> diffuse, glossy, specular, transmissive, textured;
  for (size_t i = 0; i < scene.materials.size(); ++i) {
    if (!used[i]) continue;
    const Material& m = scene.materials[i];
    const std::string& n = m.name.empty() ? format("#{}", i) : m.name;
    bool smooth = m.roughness < kSmoothRoughness && !m.roughness_texture.valid();
    switch (m.type) {
      case MaterialType::Diffuse:
        // A black diffuse surface (a pure emitter) scatters nothing.
        if (max_component(m.base_color) > 0 || m.base_color_texture.valid()) diffuse.push_back(n);
        break;
      case MaterialType::Phong:
      case MaterialType::BlinnPhong:
        diffuse.push_back(n);
        glossy.push_back(n);
        break;
      case MaterialType::Conductor:
        (smooth ? specular : glossy).push_back(n);
        break;
      case MaterialType::Mirror:
        specular.push_back(n);
        break;
      case MaterialType::Dielectric:
        (smooth ? specular : glossy).push_back(n);
        transmissive.push_back(n);
        break;
      case MaterialType::Pbr:
        if (m.metallic < 1 || m.metallic_texture.valid()) diffuse.push_back(n);
        (smooth ? specular : glossy).push_back(n);
        if (m.is_transmissive()) transmissive.push_back(n);
        break;
    }
    if (m.base_color_texture.valid() || m.roughness_texture.valid() || m.metallic_texture.valid() ||
        m.emission_texture.valid() || m.transmission_texture.valid() || m.normal_texture.valid())
      textured.push_back(n);
  }
  auto list = [](const std::vector<std::string>& v) {
    std::vector<std::string> head(v.begin(),
                                  v.begin() + static_cast<long>(std::min<size_t>(v.size(), 4)));
    return join(head, ", ") + (v.size() > 4 ? format(" and {} more", v.size() - 4) : "");
  };

  // Lights.
  note("area_lights", emissive_triangles > 0,
       emissive_triangles > 0 ? format("{} emissive triangles", emissive_triangles)
                              : "no emissive material is used");
  size_t n_delta = scene.lights.size();
  note("delta_lights", n_delta > 0,
       n_delta > 0 ? format("{} point, spot or directional lights", n_delta)
                   : "no point, spot or directional light");
  bool env = scene.environment.present() && (scene.environment.type == Environment::Type::Image ||
                                             max_component(scene.environment.radiance) > 0);
  note("environment", env,
       env ? (scene.environment.type == Environment::Type::Image
                  ? "environment map " + scene.environment.file
                  : format("constant environment {}", scene.environment.radiance))
           : "no environment (rays that escape are black)");

  // Scattering.
  note("diffuse", !diffuse.empty(),
       diffuse.empty() ? "no diffuse material" : "diffuse: " + list(diffuse));
  note("glossy", !glossy.empty(),
       glossy.empty() ? "no rough glossy material" : "glossy: " + list(glossy));
  note(
      "specular", !specular.empty(),
      specular.empty() ? "no mirror, smooth metal or smooth glass" : "specular: " + list(specular));
  note("refraction", !transmissive.empty(),
       transmissive.empty() ? "no transmissive material (no glass)"
                            : "transmissive: " + list(transmissive));

  // Paths.
  note("indirect", max_depth > 1,
       max_depth > 1 ? format("max_depth {}", max_depth) : "max_depth 1: direct light only");
  bool caustics = max_depth > 1 && !diffuse.empty() && (!specular.empty() || !transmissive.empty());
  note("caustics", caustics,
       caustics ? "light can reach diffuse surfaces through " +
                      list(!specular.empty() ? specular : transmissive)
                : "no specular or transmissive path to a diffuse surface");
  bool visible = emissive_triangles > 0 || env;
  note("visible_emitters", visible,
       visible ? "emitters or the environment can be seen" : "nothing emits visibly");
  note("textures", !textured.empty(),
       textured.empty() ? "no textured material" : "textured: " + list(textured));
  return e;
}

void force_effect(Effects& effects, const std::string& name, bool enabled) {
  bool* f = field(effects, name);
  if (!f)
    throw ConfigError({}, "integrator.effects",
                      format("unknown effect '{}'{}; known: {}", name,
                             did_you_mean(name, effect_names()), join(effect_names(), ", ")));
  *f = enabled;
  for (auto& [n, r] : effects.reasons)
    if (n == name)
      r = format("forced {} by integrator.effects (analysis: {})", enabled ? "on" : "off", r);
}

}  // namespace nrlab
