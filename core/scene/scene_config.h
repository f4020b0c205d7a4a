// Internal helpers of the YAML scene loader, shared by its translation units.
#pragma once

#include <map>
#include <string>

#include "core/config/config.h"
#include "core/scene/scene.h"

namespace nrlab::detail {

/// Name -> index maps built while a scene file is read, for references by name.
struct SceneNames {
  std::map<std::string, int> materials;
  std::map<std::string, int> textures;
};

/// Reads the `textures` list into scene.textures.
void parse_textures(const Config& root, Scene& scene, SceneNames& names);
/// Reads the `materials` list into scene.materials.
void parse_materials(const Config& root, Scene& scene, SceneNames& names);
/// Reads one material description (also used for inline `material:` maps).
Material parse_material(const Config& cfg, const SceneNames& names);

/// Reads an optional RGB colour: a list of 3 non-negative numbers, or one number for grey.
Rgb get_color(const Config& cfg, std::string_view key, const Rgb& default_value);
/// Reads a number and fails unless lo <= value <= hi (never clamps).
float get_in_range(const Config& cfg, std::string_view key, float default_value, float lo,
                   float hi);

}  // namespace nrlab::detail
