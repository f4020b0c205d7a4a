#include "core/bsdf/diffuse.h"

#include "core/base/format.h"

namespace nrlab {

std::string DiffuseBxdf::to_string() const {
  return format("DiffuseBxdf(R {})", m_r);
}

}  // namespace nrlab
