// Shapes: the procedural objects a scene file places by `type` (sphere, icosphere, box, quad,
// disk, cylinder, polygon), one registry family like integrators and samplers. A shape reads
// its keys from the object's map and returns its triangle mesh in object space; the scene
// loader adds the name, material, normal flip and transform (keys in configs/README.md).
#pragma once

#include "core/base/registry.h"
#include "core/scene/scene.h"

namespace nrlab {

class Config;

using ShapeRegistry = Registry<Mesh(const Config& object)>;

/// Every shape, by the object's `type`; filled by the registration step (register_core()).
ShapeRegistry& shape_registry();
/// Adds the built-in shapes to `registry`.
void register_builtin_shapes(ShapeRegistry& registry);

}  // namespace nrlab
