// classical/'s part of the registration step (see core/register.h): its integrators join core's
// in the one integrator registry, so `integrator.type: ao` renders through `nrlab render` like
// the path tracer. A new technique adds its files under classical/ and one line in
// register.cpp.
#pragma once

namespace nrlab::classical {

/// Registers core's components (register_core()) and classical/'s: the `ao` integrator.
/// Idempotent.
void register_classical();

}  // namespace nrlab::classical
