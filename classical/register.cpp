#include "classical/register.h"

#include <mutex>

#include "core/register.h"
#include "core/render/integrator.h"

namespace nrlab::classical {

void register_classical() {
  static std::once_flag once;
  std::call_once(once, [] {
    register_core();
    register_ao_integrator(integrator_registry());
  });
}

}  // namespace nrlab::classical
