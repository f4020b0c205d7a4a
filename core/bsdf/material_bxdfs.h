// The per-material part of building BSDFs, done once per render: integrators that shade many
// points build each untextured material's BxDF once instead of at every hit (make_bxdf()
// evaluates the material's parameters, clamps them and, for some BxDFs, precomputes Fresnel
// and albedo terms).
#pragma once

#include <optional>
#include <vector>

#include "core/bsdf/bsdf.h"

namespace nrlab {

/// The parts of bsdf(si) that path tracing reads at one shading point, made ahead for many
/// points at once (MaterialBxdfs::diffuse_ahead()).
struct BsdfAhead {
  bool made = false;          ///< the fields below are set; false: build bsdf(si) instead
  bool non_specular = false;  ///< Bsdf::has_non_specular()
  Vec3f ns;                   ///< Bsdf::shading_frame().n
  Bsdf::Eval eval;            ///< Bsdf::eval(si.wo, wi), where a wi was given
  std::optional<BsdfSample> sample;  ///< Bsdf::sample(si.wo, any u_lobe, u_dir)
};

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

  /// For every i < n with active[i]: what bsdf(si[i]) gives when its material is an
  /// untextured Lambertian without a normal texture (the most common case) and si[i]'s normals
  /// are unit (as interactions make them): has_non_specular(), the shading normal,
  /// eval(si[i].wo, wi[i]) where has_wi[i], and sample(si[i].wo, any u_lobe, (u_dir_x[i],
  /// u_dir_y[i])), bit for bit, eight points per AVX2 instruction; made = false for any other
  /// point (and everywhere without AVX2). Entries that are not active are left as they are.
  void diffuse_ahead(size_t n, const SurfaceInteraction* si, const uint8_t* active,
                     const Vec3f* wi, const uint8_t* has_wi, const float* u_dir_x,
                     const float* u_dir_y, BsdfAhead* out) const;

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
  /// Per material index, what diffuse_ahead()'s lanes read: the reflectance of a cached
  /// DiffuseBxdf without a normal texture (lanes_ok), and whether it is not black.
  struct PackedDiffuse {
    float r[3];
    int32_t lanes_ok;
    int32_t non_black;
  };
  std::vector<PackedDiffuse> m_diffuse;
};

}  // namespace nrlab
