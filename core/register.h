// Core's part of the one registration step (Mitsuba's plugin manager, pbrt-v4's Create()):
// every library exposes one register function that adds its components to the shared
// registries, and the application calls them all once (register_all() in scripts/cli/). A
// library above core calls register_core() from its own function, so a test that links only
// one library registers it and everything below with one call.
#pragma once

#include <vector>

#include "core/base/registry.h"

namespace nrlab {

/// Adds core's components to the shared registries: the integrators path, direct, albedo,
/// normals and depth, the samplers, the shapes, the `render` job kind and the sweep executors.
/// Idempotent and thread-safe (the first call registers).
void register_core();

/// The families core owns (integrators, with every library's additions, samplers, shapes), as
/// registered so far.
std::vector<ComponentFamily> core_components();

}  // namespace nrlab
