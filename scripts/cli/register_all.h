// The application's one registration step: every library adds its components to the shared
// registries (integrators, samplers, encodings, losses, optimizers, methods, job kinds). The
// CLI calls it before anything else; tests that need every library call it from their main().
#pragma once

namespace nrlab {

/// Calls every library's register function (core, datasets, classical, neural). Idempotent.
void register_all();

}  // namespace nrlab
