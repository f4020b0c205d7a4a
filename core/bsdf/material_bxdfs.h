// The per-material part of building BSDFs, done once per render: integrators that shade many
// points build each untextured material's BxDF once instead of at every hit (make_bxdf()
// evaluates the material's parameters, clamps them and, for some BxDFs, precomputes Fresnel
// and albedo terms).
#pragma once

#include <optional>
#include <vector>

#include "core/bsdf/bsdf.h"

namespace nrlab {

class MaterialBxdfs {
 public:
  MaterialBxdfs() = default;
  /// Makes the BxDF of every material of `scene` that bxdf_is_constant(). Keeps a pointer to
  /// `scene`, which must outlive this object.
  explicit MaterialBxdfs(const Scene& scene);

  /// Bsdf(scene, si), bit for bit, with the BxDF copied from the cache where the material is
  /// constant. Needs the scene given to the constructor. Inline for the common case (a cached
  /// BxDF without a normal texture): the path tracer builds one at every bounce.
  Bsdf bsdf(const SurfaceInteraction& si) const {
    if (si.material >= 0 && static_cast<size_t>(si.material) < m_constant.size()) {
      const Entry& e = m_constant[static_cast<size_t>(si.material)];
      if (e.bxdf && !e.normal_mapped) return Bsdf(*e.bxdf, si);
    }
    return textured_bsdf(si);
  }

  /// The scene the cache was made for (nullptr when default-constructed).
  const Scene* scene() const { return m_scene; }
  /// Materials whose BxDF is cached.
  size_t constant_count() const;

 private:
  /// bsdf() of every other material: textured, normal-mapped or out of the list.
  Bsdf textured_bsdf(const SurfaceInteraction& si) const;

  struct Entry {
    std::optional<Bxdf> bxdf;    ///< the BxDF of a constant material
    bool normal_mapped = false;  ///< the material has a normal texture
  };
  const Scene* m_scene = nullptr;
  std::vector<Entry> m_constant;  ///< per material index
};

}  // namespace nrlab
