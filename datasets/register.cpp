#include "datasets/register.h"

#include <mutex>

#include "core/register.h"

namespace nrlab::datasets {

void register_datasets() {
  static std::once_flag once;
  std::call_once(once, [] { register_core(); });
}

}  // namespace nrlab::datasets
