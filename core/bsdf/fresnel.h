// Fresnel reflectance of dielectric and conductor interfaces, and Schlick's approximation.
#pragma once

#include "core/math/vector.h"

namespace nrlab {

/// Unpolarized Fresnel reflectance of a dielectric interface for cos of the incident angle
/// (negative: arriving from inside) and relative IOR eta = n_inside / n_outside. 1 at total
/// internal reflection; 0 for eta = 1 except at exactly grazing incidence, where it is 1.
float fresnel_dielectric(float cos_theta_i, float eta);

/// Fresnel reflectance of a conductor with complex IOR eta + i k (relative to the outside
/// medium), per channel. Conductors are two-sided: the sign of cos_theta_i is ignored.
Rgb fresnel_conductor(float cos_theta_i, const Rgb& eta, const Rgb& k);

/// Schlick's approximation F0 + (1 - F0)(1 - |cos|)^5.
Rgb fresnel_schlick(float cos_theta_i, const Rgb& f0);
/// Scalar Schlick's approximation F0 + (1 - F0)(1 - |cos|)^5.
float fresnel_schlick(float cos_theta_i, float f0);
/// The Schlick weight (1 - |cos|)^5.
float schlick_weight(float cos_theta_i);

/// Normal-incidence reflectance ((eta - 1) / (eta + 1))^2 of a dielectric (0.04 for 1.5).
float dielectric_f0(float eta);

/// Reflectance of a thin slab (two parallel interfaces of relative IOR eta, no absorption)
/// with all inner reflections summed: R + T^2 R / (1 - R^2) for the single-interface R at
/// this angle (pbrt-v4's ThinDielectricBxDF). The slab transmits the rest.
float thin_slab_reflectance(float cos_theta_i, float eta);

}  // namespace nrlab
