#include "scripts/cli/register_all.h"

#include "classical/register.h"
#include "neural/register.h"

namespace nrlab {

void register_all() {
  neural::register_neural();      // core, datasets, neural
  classical::register_classical();  // core, classical
}

}  // namespace nrlab
