#include "classical/register.h"

#include <mutex>

#include "core/register.h"
#include "core/render/integrator.h"

namespace nrlab::classical {

// One registration function per technique, defined in its own file: a new integrator adds its
// declaration and its call here, nothing else outside its files.
void register_ao_integrator(IntegratorRegistry& registry);  // classical/integrators/ao.cpp

void register_classical() {
  static std::once_flag once;
  std::call_once(once, [] {
    register_core();
    register_ao_integrator(integrator_registry());
  });
}

}  // namespace nrlab::classical
