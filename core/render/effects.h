// "Simulate only the effects a scene calls for": the scene analysis that decides, once per
// render, which light-transport code paths an integrator needs, and says why. The path
// tracer is compiled once per combination of the switches below (template specialization),
// so a disabled effect costs nothing per sample: its code is not in the loop that runs.
#pragma once

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "core/base/json.h"

namespace nrlab {

struct Scene;
class LightSet;

/// The light-transport effects of a render. Each switch enables code in the path tracer.
struct Effects {
  // Light sources (next-event estimation and emission on hits).
  bool area_lights = false;   ///< emissive triangles: NEE on them, emission on hits, MIS
  bool delta_lights = false;  ///< point, spot and directional lights: NEE only
  bool environment = false;   ///< a constant or image environment: NEE and escaping rays
  // Scattering.
  bool diffuse = false;     ///< diffuse lobes (Lambert, Phong's diffuse part, glTF base)
  bool glossy = false;      ///< rough microfacet or Phong lobes
  bool specular = false;    ///< delta lobes (mirror, smooth conductors and glass)
  bool refraction = false;  ///< transmissive materials: eta tracking, refracted paths
  // Paths.
  bool indirect = false;  ///< more than one bounce (max_depth > 1)
  bool caustics = false;  ///< light reaching a diffuse surface through specular or glossy bounces
  bool visible_emitters = false;  ///< camera rays can see emitters or the environment
  bool textures = false;          ///< some material parameter is textured

  /// (effect, reason) for every effect, enabled or not, in a fixed order.
  std::vector<std::pair<std::string, std::string>> reasons;

  /// The switches the path tracer is specialized on, packed (see path.cpp).
  uint32_t specialization_bits() const;
  /// Enabled effect names, in a fixed order.
  std::vector<std::string> enabled() const;
  /// {"enabled": [...], "reasons": {effect: reason}} for summary.json and `nrlab info`.
  Json to_json() const;
  std::string to_string() const;
};

/// Which effects rendering `scene` with paths of at most `max_depth` bounces needs.
Effects analyze_effects(const Scene& scene, int max_depth);

/// Applies `force` entries "effect=true|false" (config `integrator.effects`), e.g. to run the
/// refraction path on a scene without glass. Unknown names are ConfigErrors listing the known.
void force_effect(Effects& effects, const std::string& name, bool enabled);
/// Every effect name.
const std::vector<std::string>& effect_names();

}  // namespace nrlab
