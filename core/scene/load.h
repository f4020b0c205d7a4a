// Scene loading entry points. A scene is named by a "spec":
//   builtin:NAME          a built-in scene (configs/scenes/builtin/NAME.yaml, embedded at build
//   time) path/to/scene.yaml    a scene file (schema documented in configs/README.md)
//   path/to/model.gltf    glTF 2.0 (.gltf or .glb) or Wavefront OBJ (.obj)
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "core/config/config.h"
#include "core/scene/scene.h"

namespace nrlab {

/// Loads, validates and returns the scene named by `spec` (see the file comment).
/// Errors: InputError / ConfigError naming the file, line and key.
Scene load_scene(const std::string& spec);
/// Builds a scene from a parsed scene document (a scene file, or a map inlined in a render
/// config). Checks for unused keys and validates the result.
Scene load_scene(const Config& scene_config, const std::string& source);

/// Names of the built-in scenes, sorted.
std::vector<std::string> builtin_scene_names();
/// The YAML text of a built-in scene; InputError listing the known names when unknown.
std::string_view builtin_scene_source(const std::string& name);

/// Reads a camera description (keys documented under "camera" in configs/README.md).
CameraDesc parse_camera(const Config& cfg);
/// Reads a `transform` value: a map (translate, rotate, scale, matrix; applied as
/// translate * rotate * scale * matrix) or a list of such single-key maps applied in order.
Transform parse_transform(const Config& transform_node);

}  // namespace nrlab
