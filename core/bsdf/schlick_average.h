// The Schlick weight (1 - wo . wm)^5 averaged over the GGX normals visible from wo: how much of
// the light a rough Schlick-Fresnel specular layer can reflect, at most, which is what the
// diffuse base under it (PbrBxdf) may not use. Tabulated over (cos_o, roughness) on first use.
#pragma once

namespace nrlab {

/// S(mu, r) = E[(1 - wo . wm)^5] over normals wm visible from wo (cos(wo) = mu in [0, 1]) for
/// Trowbridge-Reitz with alpha = r^2, bilinear in a 33 x 33 table over (sqrt(mu), r), computed
/// on first use (~20 ms: Gauss-Legendre x midpoint quadrature over the disk that the
/// visible-normal sampler warps, 8 x 16 points each, error ~2e-4). sqrt(mu) resolves the bump
/// of width ~alpha that S has near grazing incidence. Interpolation errs by up to 4e-3 (both
/// signs, largest for cos_o < 0.1 and roughness < 0.3, measured against adaptive quadrature).
/// For a smooth surface (r = 0) S is (1 - mu)^5.
float average_schlick_weight(float cos_theta, float roughness);

/// The cosine-weighted hemispherical average 2 integral_0^1 S(mu, r) mu dmu of the same
/// interpolated table (exact for the piecewise-linear interpolant in mu).
float hemispherical_average_schlick_weight(float roughness);

}  // namespace nrlab
