#include "core/bsdf/material_bxdfs.h"

#include <bit>
#include <cstddef>
#include <type_traits>

#include "core/accel/hit.h"
#include "core/math/lanes8.h"
#include "core/scene/scene.h"

namespace nrlab {

namespace {

#ifdef __AVX2__
// The lanes of diffuse_ahead() repeat the scalar operations of Bsdf(bxdf, si) (init_frame(),
// Frame::from_z()), Bsdf::eval() and Bsdf::sample() with a DiffuseBxdf one for one, in the
// same order; this file, bsdf.cpp and the path tracer are compiled without floating-point
// contraction (core/CMakeLists.txt), so each lane rounds as the scalar code does.
struct V3 {
  __m256 x, y, z;
};
inline __m256 mul(__m256 a, __m256 b) {
  return _mm256_mul_ps(a, b);
}
inline __m256 add(__m256 a, __m256 b) {
  return _mm256_add_ps(a, b);
}
inline __m256 sub(__m256 a, __m256 b) {
  return _mm256_sub_ps(a, b);
}
inline __m256 dot(const V3& a, const V3& b) {
  return add(add(mul(a.x, b.x), mul(a.y, b.y)), mul(a.z, b.z));
}
inline __m256 cmp_gt(__m256 a, __m256 b) {
  return _mm256_cmp_ps(a, b, _CMP_GT_OQ);
}
inline __m256 cmp_lt(__m256 a, __m256 b) {
  return _mm256_cmp_ps(a, b, _CMP_LT_OQ);
}
/// a != b or unordered: what `!(a == b)` is in scalar code.
inline __m256 cmp_ne(__m256 a, __m256 b) {
  return _mm256_cmp_ps(a, b, _CMP_NEQ_UQ);
}
inline __m256 both_or_neither(__m256 a, __m256 b) {
  return _mm256_xor_ps(_mm256_xor_ps(a, b), _mm256_castsi256_ps(_mm256_set1_epi32(-1)));
}

/// Bsdf::consistent() given dot(wo, ng), dot(wi, ng) and the local z of wo and wi.
inline __m256 consistent(__m256 go, __m256 gi, __m256 wo_z, __m256 wi_z) {
  const __m256 zero = _mm256_setzero_ps();
  const __m256 nonzero = _mm256_and_ps(_mm256_and_ps(cmp_ne(go, zero), cmp_ne(gi, zero)),
                                       _mm256_and_ps(cmp_ne(wo_z, zero), cmp_ne(wi_z, zero)));
  const __m256 geometric_reflection = both_or_neither(cmp_gt(go, zero), cmp_gt(gi, zero));
  const __m256 shading_reflection = both_or_neither(cmp_gt(wo_z, zero), cmp_gt(wi_z, zero));
  return _mm256_and_ps(nonzero, both_or_neither(geometric_reflection, shading_reflection));
}

/// diffuse_ahead() for up to eight consecutive points (`lanes` of them); `table` holds
/// MaterialBxdfs::PackedDiffuse rows (5 values each), `rows` of them.
void diffuse_ahead8(const float* table, int rows, const SurfaceInteraction* si,
                    const uint8_t* active, const Vec3f* wi, const uint8_t* has_wi,
                    const float* u_dir_x, const float* u_dir_y, size_t lanes, BsdfAhead* out) {
  static_assert(std::is_standard_layout_v<SurfaceInteraction> &&
                sizeof(SurfaceInteraction) % sizeof(float) == 0);
  const int on = lanes8::active_bits(active, lanes);
  const int with_wi = on & lanes8::active_bits(has_wi, lanes);
  if (!on) return;
  const __m256 zero = _mm256_setzero_ps(), one = _mm256_set1_ps(1.f);
  const __m256 sign_bit = _mm256_set1_ps(-0.f);
  const __m256i izero = _mm256_setzero_si256();
  const __m256i on_mask = lanes8::mask(on), wi_mask = lanes8::mask(with_wi);

  // The points' fields, gathered by lane; lanes that are off read nothing.
  constexpr int kSiStride = static_cast<int>(sizeof(SurfaceInteraction) / sizeof(float));
  const __m256i si_row = lanes8::strided(kSiStride);
  const float* si_f = reinterpret_cast<const float*>(si);
  auto si_v3 = [&](size_t offset) {
    const float* f = si_f + offset / sizeof(float);
    const __m256 m = _mm256_castsi256_ps(on_mask);
    return V3{_mm256_mask_i32gather_ps(zero, f, si_row, m, 4),
              _mm256_mask_i32gather_ps(zero, f + 1, si_row, m, 4),
              _mm256_mask_i32gather_ps(zero, f + 2, si_row, m, 4)};
  };
  const __m256i material = _mm256_mask_i32gather_epi32(
      izero, reinterpret_cast<const int*>(si_f) + offsetof(SurfaceInteraction, material) / 4,
      si_row, on_mask, 4);
  const __m256i in_range = _mm256_and_si256(_mm256_cmpgt_epi32(material, _mm256_set1_epi32(-1)),
                                            _mm256_cmpgt_epi32(_mm256_set1_epi32(rows), material));
  const __m256i row = _mm256_mullo_epi32(_mm256_and_si256(material, in_range), _mm256_set1_epi32(5));
  const int* table_i = reinterpret_cast<const int*>(table);
  int made = on & _mm256_movemask_ps(_mm256_castsi256_ps(_mm256_and_si256(
                      in_range, _mm256_cmpgt_epi32(_mm256_i32gather_epi32(table_i + 3, row, 4), izero))));

  const V3 n = si_v3(offsetof(SurfaceInteraction, n));
  const V3 sn = si_v3(offsetof(SurfaceInteraction, shading_n));
  const V3 wo = si_v3(offsetof(SurfaceInteraction, wo));
  // init_frame(): unit_or() keeps a unit n (others go to the scalar code); a shading normal
  // equal to n bit for bit is flat, another one is faced forward.
  const __m256 lo = _mm256_set1_ps(1 - 1e-6f), hi = _mm256_set1_ps(1 + 1e-6f);
  auto is_unit = [&](const V3& v) {
    const __m256 len2 = dot(v, v);
    return _mm256_and_ps(_mm256_cmp_ps(len2, lo, _CMP_GE_OQ), _mm256_cmp_ps(len2, hi, _CMP_LE_OQ));
  };
  auto same_bits = [](__m256 a, __m256 b) {
    return _mm256_cmpeq_epi32(_mm256_castps_si256(a), _mm256_castps_si256(b));
  };
  const __m256 flat = _mm256_castsi256_ps(_mm256_and_si256(
      _mm256_and_si256(same_bits(sn.x, n.x), same_bits(sn.y, n.y)), same_bits(sn.z, n.z)));
  made &= _mm256_movemask_ps(_mm256_and_ps(is_unit(n), _mm256_or_ps(flat, is_unit(sn))));
  if (!made) {
    for (size_t k = 0; k < lanes; ++k)
      if (on >> k & 1) out[k].made = false;
    return;
  }
  const __m256 flip = cmp_lt(dot(sn, n), zero);
  auto facing = [&](__m256 s_c, __m256 n_c) {
    return _mm256_blendv_ps(_mm256_blendv_ps(s_c, _mm256_xor_ps(s_c, sign_bit), flip), n_c, flat);
  };
  const V3 ns{facing(sn.x, n.x), facing(sn.y, n.y), facing(sn.z, n.z)};
  // Frame::from_z(ns).
  const __m256 sign = _mm256_or_ps(_mm256_and_ps(ns.z, sign_bit), one);
  const __m256 a = _mm256_div_ps(_mm256_set1_ps(-1.f), add(sign, ns.z));
  const __m256 b = mul(mul(ns.x, ns.y), a);
  const V3 fs{add(one, mul(mul(mul(sign, ns.x), ns.x), a)), mul(sign, b),
              mul(_mm256_xor_ps(sign, sign_bit), ns.x)};
  const V3 ft{b, add(sign, mul(mul(ns.y, ns.y), a)), _mm256_xor_ps(ns.y, sign_bit)};
  auto to_local = [&](const V3& v) { return V3{dot(v, fs), dot(v, ft), dot(v, ns)}; };

  // The reflectance R / pi.
  const __m256 inv_pi = _mm256_set1_ps(kInvPi);
  const V3 f{mul(_mm256_i32gather_ps(table, row, 4), inv_pi),
             mul(_mm256_i32gather_ps(table + 1, row, 4), inv_pi),
             mul(_mm256_i32gather_ps(table + 2, row, 4), inv_pi)};
  const int non_black = _mm256_movemask_ps(
      _mm256_castsi256_ps(_mm256_cmpgt_epi32(_mm256_i32gather_epi32(table_i + 4, row, 4), izero)));

  // eval(wo, wi).
  const V3 wo_l = to_local(wo);
  const __m256 go = dot(wo, n);
  const __m256i wi_row = lanes8::strided(3);
  const float* wi_f = reinterpret_cast<const float*>(wi);
  const __m256 wm = _mm256_castsi256_ps(wi_mask);
  const V3 wiv{_mm256_mask_i32gather_ps(zero, wi_f, wi_row, wm, 4),
               _mm256_mask_i32gather_ps(zero, wi_f + 1, wi_row, wm, 4),
               _mm256_mask_i32gather_ps(zero, wi_f + 2, wi_row, wm, 4)};
  const V3 wi_l = to_local(wiv);
  const __m256 same_side = _mm256_or_ps(_mm256_and_ps(cmp_gt(wo_l.z, zero), cmp_gt(wi_l.z, zero)),
                                        _mm256_and_ps(cmp_lt(wo_l.z, zero), cmp_lt(wi_l.z, zero)));
  const __m256 lit = _mm256_and_ps(consistent(go, dot(wiv, n), wo_l.z, wi_l.z), same_side);
  const __m256 eval_pdf = _mm256_and_ps(mul(_mm256_andnot_ps(sign_bit, wi_l.z), inv_pi), lit);

  // sample(wo, u): the cosine-weighted direction of square_to_cosine_hemisphere().
  const __m256 ux = _mm256_maskload_ps(u_dir_x, on_mask), uy = _mm256_maskload_ps(u_dir_y, on_mask);
  const __m256 two = _mm256_set1_ps(2.f);
  const __m256 ox = sub(mul(two, ux), one), oy = sub(mul(two, uy), one);
  const __m256 centre = _mm256_and_ps(_mm256_cmp_ps(ox, zero, _CMP_EQ_OQ), _mm256_cmp_ps(oy, zero, _CMP_EQ_OQ));
  const __m256 x_wedge = cmp_gt(_mm256_andnot_ps(sign_bit, ox), _mm256_andnot_ps(sign_bit, oy));
  const __m256 r = _mm256_blendv_ps(oy, ox, x_wedge);
  const __m256 angle = mul(_mm256_set1_ps(kPiOver4), _mm256_div_ps(_mm256_blendv_ps(ox, oy, x_wedge), r));
  const __m256 a2 = mul(angle, angle);
  const __m256 sin_a = add(
      angle, mul(mul(angle, a2),
                 add(_mm256_set1_ps(-1.6666654611e-1f),
                     mul(a2, add(_mm256_set1_ps(8.3321608736e-3f), mul(a2, _mm256_set1_ps(-1.9515295891e-4f)))))));
  const __m256 cos_a = add(
      sub(one, mul(_mm256_set1_ps(0.5f), a2)),
      mul(mul(a2, a2),
          add(_mm256_set1_ps(4.166664568298827e-2f),
              mul(a2, add(_mm256_set1_ps(-1.388731625493765e-3f), mul(a2, _mm256_set1_ps(2.443315711809948e-5f)))))));
  const __m256 dx = _mm256_andnot_ps(centre, _mm256_blendv_ps(mul(r, sin_a), mul(r, cos_a), x_wedge));
  const __m256 dy = _mm256_andnot_ps(centre, _mm256_blendv_ps(mul(r, cos_a), mul(r, sin_a), x_wedge));
  const __m256 z = _mm256_sqrt_ps(_mm256_max_ps(sub(sub(one, mul(dx, dx)), mul(dy, dy)), zero));
  const __m256 dz = _mm256_blendv_ps(z, _mm256_xor_ps(z, sign_bit), cmp_lt(wo_l.z, zero));
  const __m256 sample_pdf = mul(_mm256_andnot_ps(sign_bit, dz), inv_pi);
  const V3 wi_w{add(add(mul(fs.x, dx), mul(ft.x, dy)), mul(ns.x, dz)),
                add(add(mul(fs.y, dx), mul(ft.y, dy)), mul(ns.y, dz)),
                add(add(mul(fs.z, dx), mul(ft.z, dy)), mul(ns.z, dz))};
  const __m256 pdf_ok =
      _mm256_and_ps(cmp_lt(_mm256_andnot_ps(sign_bit, sample_pdf), _mm256_set1_ps(kInfinity)),
                    cmp_gt(sample_pdf, zero));
  const __m256 f_positive = _mm256_or_ps(_mm256_or_ps(cmp_gt(f.x, zero), cmp_gt(f.y, zero)), cmp_gt(f.z, zero));
  const int sampled =
      non_black &
      _mm256_movemask_ps(_mm256_and_ps(
          _mm256_and_ps(_mm256_and_ps(cmp_ne(wo_l.z, zero), cmp_ne(go, zero)), cmp_ne(dz, zero)),
          _mm256_and_ps(_mm256_and_ps(consistent(go, dot(wi_w, n), wo_l.z, dz), pdf_ok), f_positive)));

  alignas(32) float o_ns[3][8], o_f[3][8], o_eval_pdf[8], o_wi[3][8], o_pdf[8], o_lit[8];
  _mm256_store_ps(o_ns[0], ns.x);
  _mm256_store_ps(o_ns[1], ns.y);
  _mm256_store_ps(o_ns[2], ns.z);
  _mm256_store_ps(o_f[0], f.x);
  _mm256_store_ps(o_f[1], f.y);
  _mm256_store_ps(o_f[2], f.z);
  _mm256_store_ps(o_lit, lit);
  _mm256_store_ps(o_eval_pdf, eval_pdf);
  _mm256_store_ps(o_wi[0], wi_w.x);
  _mm256_store_ps(o_wi[1], wi_w.y);
  _mm256_store_ps(o_wi[2], wi_w.z);
  _mm256_store_ps(o_pdf, sample_pdf);
  // Each field written once (no default record copied over them: see choose_and_sample()).
  for (size_t k = 0; k < lanes; ++k) {
    if (!(on >> k & 1)) continue;
    BsdfAhead& o = out[k];
    o.made = made >> k & 1;
    if (!o.made) continue;
    o.non_specular = non_black >> k & 1;
    o.ns = Vec3f(o_ns[0][k], o_ns[1][k], o_ns[2][k]);
    const Rgb fk(o_f[0][k], o_f[1][k], o_f[2][k]);
    if (with_wi >> k & 1) {
      // Eval{} when inconsistent or on the other side: zeros, as the scalar code.
      const bool lit_k = std::bit_cast<uint32_t>(o_lit[k]) != 0;
      o.eval.f = lit_k ? fk : Rgb(0.f);
      o.eval.pdf = o_eval_pdf[k];
    }
    if (sampled >> k & 1) {
      BsdfSample& s = o.sample.emplace();
      s.f = fk;
      s.wi = Vec3f(o_wi[0][k], o_wi[1][k], o_wi[2][k]);
      s.pdf = o_pdf[k];
      s.flags = kBxdfReflection | kBxdfDiffuse;
      s.eta = 1.f;
    } else {
      o.sample.reset();
    }
  }
}
#endif

}  // namespace


MaterialBxdfs::MaterialBxdfs(const Scene& scene) : m_scene(&scene) {
  m_constant.resize(scene.materials.size());
  for (size_t m = 0; m < scene.materials.size(); ++m) {
    const Material& mat = scene.materials[m];
    // A constant material ignores uv: any point gives its BxDF.
    if (bxdf_is_constant(mat)) m_constant[m].bxdf = make_bxdf(scene, mat, Vec2f(0.f));
    m_constant[m].normal_mapped = mat.normal_texture.valid();
  }
  m_diffuse.resize(m_constant.size());
  for (size_t m = 0; m < m_constant.size(); ++m) {
    PackedDiffuse& d = m_diffuse[m];
    const Entry& e = m_constant[m];
    const DiffuseBxdf* diffuse = e.bxdf ? std::get_if<DiffuseBxdf>(&*e.bxdf) : nullptr;
    d.lanes_ok = diffuse && !e.normal_mapped;
    const Rgb r = diffuse ? diffuse->r() : Rgb(0.f);
    for (int c = 0; c < 3; ++c) d.r[c] = r[c];
    d.non_black = diffuse && diffuse->flags() != kBxdfNone;
  }
}

void MaterialBxdfs::diffuse_ahead(size_t n, const SurfaceInteraction* si, const uint8_t* active,
                                  const Vec3f* wi, const uint8_t* has_wi, const float* u_dir_x,
                                  const float* u_dir_y, BsdfAhead* out) const {
  static_assert(sizeof(PackedDiffuse) == 5 * sizeof(float));
#ifdef __AVX2__
  if (!m_diffuse.empty()) {
    const float* table = reinterpret_cast<const float*>(m_diffuse.data());
    for (size_t i = 0; i < n; i += 8)
      diffuse_ahead8(table, static_cast<int>(m_diffuse.size()), si + i, active + i, wi + i,
                     has_wi + i, u_dir_x + i, u_dir_y + i, std::min<size_t>(8, n - i), out + i);
    return;
  }
#endif
  (void)si, (void)wi, (void)has_wi, (void)u_dir_x, (void)u_dir_y;
  for (size_t i = 0; i < n; ++i)
    if (active[i]) out[i].made = false;
}

Bsdf MaterialBxdfs::textured_bsdf(const SurfaceInteraction& si) const {
  if (si.material >= 0 && static_cast<size_t>(si.material) < m_constant.size()) {
    const auto m = static_cast<size_t>(si.material);
    if (const std::optional<Bxdf>& b = m_constant[m].bxdf)
      return Bsdf(*m_scene, si, m_scene->materials[m], *b);
  }
  return Bsdf(*m_scene, si);
}

size_t MaterialBxdfs::constant_count() const {
  size_t n = 0;
  for (const auto& e : m_constant) n += e.bxdf.has_value() ? 1 : 0;
  return n;
}

}  // namespace nrlab
