#include "core/base/check.h"

namespace nrlab::detail {

void check_failed(const char* file, int line, const char* expression, const std::string& values) {
  throw InternalError(
      format("{}:{}: internal check failed: {} {}", file, line, expression, values));
}

}  // namespace nrlab::detail
