// Arbitrary output variables (AOVs) of the first surface each camera ray hits, rendered
// alongside any integrator: albedo, shading normal, depth, world position and material id.
// Datasets use them as ground truth for depth and normals; the report shows them.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "core/render/film.h"

namespace nrlab {

class Config;
struct Material;
struct RenderContext;
struct Scene;
struct Ray;

enum class Aov { Albedo, Normal, Depth, Position, MaterialId };
std::string to_string(Aov aov);
/// "albedo", "normal", "depth", "position", "material_id".
const std::vector<std::string>& aov_names();

/// Reads the list `key` of AOV names (ConfigError for an unknown one).
std::vector<Aov> parse_aovs(const Config& cfg, std::string_view key);

/// The colour a material "is": base colour with textures; for a conductor given by its complex
/// IOR, the Fresnel reflectance at normal incidence ((eta-1)^2 + k^2) / ((eta+1)^2 + k^2).
Rgb material_albedo(const Scene& scene, const Material& material, const Vec2f& uv);

/// Accumulates the requested AOVs. Albedo, normal, depth and position are averaged over a
/// pixel's samples (alpha = coverage); material id is not averageable, so it is the id seen by
/// the pixel's first sample (-1 for a miss).
class AovBuffers {
 public:
  AovBuffers(Vec2i resolution, std::vector<Aov> aovs);
  bool empty() const { return m_aovs.empty(); }
  const std::vector<Aov>& aovs() const { return m_aovs; }

  /// Traces `ray` (one camera sample of pixel (x, y)) and adds its AOVs. Thread-safe for
  /// distinct pixels.
  void add(int x, int y, int sample_index, const Ray& ray, const RenderContext& ctx,
           FilmStats& stats);
  /// The image of one AOV: RGBA for the averaged ones (the mean over covered samples, alpha =
  /// coverage; depth is the distance along the ray in R, G and B), RGB for material id (the id
  /// in all three). Empty when `aov` was not requested.
  Image image(Aov aov) const;

 private:
  Vec2i m_resolution;
  std::vector<Aov> m_aovs;
  std::vector<Film> m_films;         // per averaged AOV, in m_aovs order (unused for material id)
  std::vector<float> m_material_id;  // per pixel
};

}  // namespace nrlab
