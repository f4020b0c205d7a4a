#include "core/bsdf/diffuse.h"

#include "core/base/format.h"
#include "core/sampling/warp.h"

namespace nrlab {

Rgb DiffuseBxdf::eval(const Vec3f& wo, const Vec3f& wi, TransportMode) const {
  return same_hemisphere(wo, wi) ? m_r * kInvPi : Rgb(0.f);
}

float DiffuseBxdf::pdf(const Vec3f& wo, const Vec3f& wi, TransportMode) const {
  return same_hemisphere(wo, wi) ? std::abs(wi.z) * kInvPi : 0.f;
}

std::optional<BsdfSample> DiffuseBxdf::sample(const Vec3f& wo, float, const Vec2f& u,
                                              TransportMode) const {
  if (wo.z == 0 || flags() == kBxdfNone) return std::nullopt;
  Vec3f wi = square_to_cosine_hemisphere(u);
  if (wo.z < 0) wi.z = -wi.z;
  // The disk's rim lifts to z = 0, a direction with no density and no contribution.
  if (wi.z == 0) return std::nullopt;
  return BsdfSample{m_r * kInvPi, wi, std::abs(wi.z) * kInvPi, kBxdfReflection | kBxdfDiffuse, 1.f};
}

uint32_t DiffuseBxdf::flags() const {
  return max_component(m_r) > 0 ? kBxdfReflection | kBxdfDiffuse : kBxdfNone;
}

std::string DiffuseBxdf::to_string() const {
  return format("DiffuseBxdf(R {})", m_r);
}

}  // namespace nrlab
