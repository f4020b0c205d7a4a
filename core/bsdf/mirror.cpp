#include "core/bsdf/mirror.h"

#include "core/base/format.h"

namespace nrlab {

Rgb MirrorBxdf::eval(const Vec3f&, const Vec3f&, TransportMode) const {
  return Rgb(0.f);
}

float MirrorBxdf::pdf(const Vec3f&, const Vec3f&, TransportMode) const {
  return 0.f;
}

std::optional<BsdfSample> MirrorBxdf::sample(const Vec3f& wo, float, const Vec2f&,
                                             TransportMode) const {
  if (wo.z == 0 || flags() == kBxdfNone) return std::nullopt;
  const Vec3f wi = reflect_z(wo);
  return BsdfSample{m_r / std::abs(wi.z), wi, 1.f, kBxdfReflection | kBxdfSpecular, 1.f};
}

uint32_t MirrorBxdf::flags() const {
  return max_component(m_r) > 0 ? kBxdfReflection | kBxdfSpecular : kBxdfNone;
}

std::string MirrorBxdf::to_string() const {
  return format("MirrorBxdf(R {})", m_r);
}

}  // namespace nrlab
