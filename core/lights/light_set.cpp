// LightSet: builds every light of a scene, chooses among them by power (pbrt-v4's
// PowerLightSampler) and dispatches per kind. The kinds live in their own files.
#include <atomic>
#include <cmath>
#include <cstddef>

#include "core/base/check.h"
#include "core/base/error.h"
#include "core/base/format.h"
#include "core/base/stats.h"
#include "core/lights/area_light.h"
#include "core/lights/environment_lights.h"
#include "core/lights/light.h"
#include "core/lights/punctual_lights.h"
#include "core/math/lanes8.h"
#include "core/sampling/distribution.h"
#include "core/scene/scene.h"

namespace nrlab {

std::string to_string(LightKind kind) {
  switch (kind) {
    case LightKind::Area:
      return "area";
    case LightKind::Point:
      return "point";
    case LightKind::Spot:
      return "spot";
    case LightKind::Directional:
      return "directional";
    case LightKind::ConstantEnvironment:
      return "constant_environment";
    case LightKind::ImageEnvironment:
      return "image_environment";
  }
  return "unknown";
}

namespace {

// --- Counters (buffered per thread, as core/accel's ray counts) ------------------------------

struct LightCounters {
  Counter& samples = counter("lights.samples");
  Counter& rejected = counter("lights.samples_rejected");
  Counter& nans = counter("lights.nans_caught");
};

/// Set once the counters may be gone (threads outliving static destruction drop their counts).
std::atomic<bool> g_counters_gone{false};

/// Destroyed before the counter registry, which counters() constructs first.
struct CountersGuard {
  ~CountersGuard() { g_counters_gone.store(true); }
};

LightCounters& counters() {
  static LightCounters c;
  static CountersGuard guard;
  return c;
}

/// One thread's counts since its last flush.
struct ThreadLightCounts {
  static constexpr int64_t kFlushEvery = 256;
  int64_t samples = 0, rejected = 0, nans = 0;

  ~ThreadLightCounts() { flush(); }
  void flush() {
    if (g_counters_gone.load(std::memory_order_relaxed)) return;
    LightCounters& c = counters();
    if (samples) c.samples.add(samples);
    if (rejected) c.rejected.add(rejected);
    if (nans) c.nans.add(nans);
    samples = rejected = nans = 0;
  }
  void count(bool accepted, bool nan) {
    ++samples;
    if (!accepted) ++rejected;
    if (nan) ++nans;
    if (samples >= kFlushEvery) flush();
  }
};

thread_local ThreadLightCounts t_counts;

/// Tolerance of the rotation test of world_from_env: a rotation built from float angles is
/// orthonormal to ~1e-7; anything off by 1e-3 scales or shears, which the solid-angle pdf
/// (computed for unit directions) would not account for.
constexpr float kRotationTolerance = 1e-3f;

bool is_rotation(const Transform& t) {
  const Matrix3 m = t.matrix().linear();
  const Matrix3 mtm = m.transpose() * m;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c)
      if (!(std::abs(mtm.m[r][c] - (r == c ? 1.f : 0.f)) <= kRotationTolerance)) return false;
  return m.determinant() > 0;
}

SceneSphere scene_sphere(const Scene& scene) {
  SceneSphere s;
  const Bounds3f b = scene.bounds();
  if (b.empty() || !is_finite(b.min) || !is_finite(b.max)) return s;
  s.center = b.center();
  const float r = b.bounding_radius();
  // A single point (or no extent at all) has no radius to quote power with: keep 1.
  if (r > 0 && std::isfinite(r)) s.radius = r;
  return s;
}

/// The texture coordinates of triangle `t` of `mesh` for an emitter (see TriangleUvs).
TriangleUvs triangle_uvs(const Mesh& mesh, const Vec3u& t, const AreaEmitter& e) {
  TriangleUvs uv;
  const uint32_t idx[3] = {t.x, t.y, t.z};
  // What SurfaceInteraction::uv reports: UV set 0, or the barycentrics (b1, b2).
  const Vec2f corners[3] = {{0, 0}, {1, 0}, {0, 1}};
  for (int k = 0; k < 3; ++k) uv.hit[k] = mesh.uvs.empty() ? corners[k] : mesh.uvs[idx[k]];
  // The texture's set; a missing second set falls back to the first, as for a hit.
  uv.same = !(e.ref.uv_set == 1 && !mesh.uvs1.empty());
  for (int k = 0; k < 3; ++k) uv.tex[k] = uv.same ? uv.hit[k] : mesh.uvs1[idx[k]];
  return uv;
}

}  // namespace

// --- Impl ------------------------------------------------------------------------------------

struct LightSet::Impl {
  /// A light: its kind and its index in that kind's array.
  struct Ref {
    LightKind kind;
    uint32_t index;
  };
  /// Area lights of one instance: light first + triangle, or first + local[triangle] when
  /// some triangles are no light (local[t] = -1).
  struct InstanceLights {
    int64_t first = -1;
    uint32_t triangles = 0;
    std::vector<int32_t> local;
  };

  SceneSphere sphere;
  std::vector<AreaEmitter> emitters;  ///< one per material (used by the emissive ones)
  std::vector<TriangleUvs> uvs;       ///< textured area lights' UVs (reserved, never moved)
  std::vector<AreaLight> area;
  std::vector<PointLight> points;
  std::vector<SpotLight> spots;
  std::vector<DirectionalLight> directionals;
  std::optional<ConstantEnvironment> constant_env;
  std::optional<ImageEnvironment> image_env;
  std::vector<Ref> lights;
  std::vector<Rgb> power;
  AliasTable choice;  ///< light selection by power, in constant time
  int64_t environment = -1;
  std::vector<InstanceLights> instances;
  /// Per area light, what choose_and_sample()'s vector lanes read: corners, normal, area,
  /// radiance, and whether the lanes may sample it (an untextured emitter of non-black,
  /// finite radiance) and it is two-sided. Indexed like `area` (area lights come first, so
  /// also by light index).
  struct PackedArea {
    float p[9];
    float n[3];
    float area;
    float L[3];
    int32_t lanes_ok;
    int32_t double_sided;
  };
  std::vector<PackedArea> packed;

  Impl() = default;
  // Area lights point into emitters and uvs: no copies.
  Impl(const Impl&) = delete;
  Impl& operator=(const Impl&) = delete;

  void build_area_lights(const Scene& scene);
  void build_analytic_lights(const Scene& scene);
  void build_environment(const Scene& scene);
  void build_choice(const Scene& scene);
  const Ref& ref(size_t light) const {
    NR_CHECK(light, <, lights.size());
    return lights[light];
  }
  /// LightSet::sample_li() without the counting; `nan` is set when a non-finite sample was
  /// dropped.
  std::optional<LightLiSample> sample_li(size_t light, const LightSampleContext& ctx,
                                         const Vec2f& u, bool& nan) const;
#ifdef __AVX2__
  /// choose_and_sample() for up to eight consecutive entries (`lanes` of them).
  void choose_and_sample8(const LightSampleContext* ctx, const float* u_light,
                          const float* u_point_x, const float* u_point_y, const uint8_t* active,
                          size_t lanes, LightChoice* out) const;
#endif
};

void LightSet::Impl::build_area_lights(const Scene& scene) {
  // 1. One emitter per emissive material.
  emitters.resize(scene.materials.size());
  for (size_t m = 0; m < scene.materials.size(); ++m) {
    const Material& mat = scene.materials[m];
    if (!mat.is_emissive()) continue;
    if (!is_valid_emission(mat.emitted_radiance()))
      throw InputError(scene.source, format("material '{}': emission {} x strength {} is negative "
                                            "or not finite",
                                            mat.name, mat.emission, mat.emission_strength));
    emitters[m] = AreaEmitter::from_material(scene, mat);
  }
  auto emitter_of = [&](const Mesh& mesh) -> const AreaEmitter* {
    if (mesh.material < 0 || static_cast<size_t>(mesh.material) >= scene.materials.size())
      return nullptr;
    const auto m = static_cast<size_t>(mesh.material);
    return scene.materials[m].is_emissive() ? &emitters[m] : nullptr;
  };

  // 2. Reserve, so that the UV records the lights point to never move.
  size_t n_area = 0, n_textured = 0;
  for (const Instance& inst : scene.instances) {
    const Mesh& mesh = scene.meshes[static_cast<size_t>(inst.mesh)];
    if (const AreaEmitter* e = emitter_of(mesh)) {
      n_area += mesh.triangles.size();
      if (e->texture) n_textured += mesh.triangles.size();
    }
  }
  area.reserve(n_area);
  uvs.reserve(n_textured);

  // 3. One light per triangle of positive world-space area.
  instances.resize(scene.instances.size());
  for (size_t i = 0; i < scene.instances.size(); ++i) {
    const Instance& inst = scene.instances[i];
    const Mesh& mesh = scene.meshes[static_cast<size_t>(inst.mesh)];
    InstanceLights& il = instances[i];
    il.triangles = static_cast<uint32_t>(mesh.triangles.size());
    const AreaEmitter* e = emitter_of(mesh);
    if (!e) continue;
    NR_CHECK(mesh.triangles.size(), <, size_t{1} << 31);
    il.first = static_cast<int64_t>(area.size());
    const bool mirrored = inst.world_from_object.swaps_handedness();
    for (size_t t = 0; t < mesh.triangles.size(); ++t) {
      const Vec3u& tri = mesh.triangles[t];
      const std::array<Vec3f, 3> p = {inst.world_from_object.point(mesh.positions[tri.x]),
                                      inst.world_from_object.point(mesh.positions[tri.y]),
                                      inst.world_from_object.point(mesh.positions[tri.z])};
      const auto g = AreaLight::world_geometry(p, mirrored);
      if (!g && il.local.empty()) {
        // The first triangle that is no light: from here on the mapping needs a table.
        il.local.resize(mesh.triangles.size());
        for (size_t k = 0; k < t; ++k) il.local[k] = static_cast<int32_t>(k);
      }
      if (!il.local.empty())
        il.local[t] = g ? static_cast<int32_t>(static_cast<int64_t>(area.size()) - il.first) : -1;
      if (!g) continue;
      const TriangleUvs* uv = nullptr;
      if (e->texture) {
        uvs.push_back(triangle_uvs(mesh, tri, *e));
        uv = &uvs.back();
      }
      area.emplace_back(g->p, g->n, g->area, e, uv);
      PackedArea& pa = packed.emplace_back();
      for (int c = 0; c < 3; ++c) {
        for (int k = 0; k < 3; ++k) pa.p[3 * c + k] = g->p[static_cast<size_t>(c)][k];
        pa.n[c] = g->n[c];
        pa.L[c] = e->radiance[c];
      }
      pa.area = g->area;
      pa.lanes_ok = !e->texture && is_finite(e->radiance) && !is_black(e->radiance);
      pa.double_sided = e->double_sided;
      lights.push_back({LightKind::Area, static_cast<uint32_t>(area.size() - 1)});
    }
  }
}

void LightSet::Impl::build_analytic_lights(const Scene& scene) {
  for (const Light& l : scene.lights) {
    auto fail = [&](const std::string& what) {
      throw InputError(scene.source,
                       format("{} light '{}': {}", nrlab::to_string(l.type), l.name, what));
    };
    if (!is_valid_emission(l.intensity))
      fail(format("intensity {} is negative or not finite", l.intensity));
    const bool directed = l.type != Light::Type::Point;
    if (directed && (!is_finite(l.direction) || !(length_squared(l.direction) > 0)))
      fail(format("direction {} is zero or not finite", l.direction));
    if (l.type != Light::Type::Directional && !is_finite(l.position))
      fail(format("position {} is not finite", l.position));
    switch (l.type) {
      case Light::Type::Point:
        points.emplace_back(l);
        lights.push_back({LightKind::Point, static_cast<uint32_t>(points.size() - 1)});
        break;
      case Light::Type::Spot:
        if (!(l.inner_cone_deg >= 0 && l.inner_cone_deg <= l.outer_cone_deg &&
              l.outer_cone_deg <= 180))
          fail(format("cone angles inner {} and outer {} need 0 <= inner <= outer <= 180 degrees",
                      l.inner_cone_deg, l.outer_cone_deg));
        spots.emplace_back(l);
        lights.push_back({LightKind::Spot, static_cast<uint32_t>(spots.size() - 1)});
        break;
      case Light::Type::Directional:
        directionals.emplace_back(l, sphere);
        lights.push_back({LightKind::Directional, static_cast<uint32_t>(directionals.size() - 1)});
        break;
    }
  }
}

void LightSet::Impl::build_environment(const Scene& scene) {
  const Environment& env = scene.environment;
  if (!env.present()) return;
  const std::string where = env.file.empty() ? scene.source : env.file;
  if (!is_valid_emission(env.radiance))
    throw InputError(where,
                     format("environment radiance {} is negative or not finite", env.radiance));
  environment = static_cast<int64_t>(lights.size());
  if (env.type == Environment::Type::Constant) {
    constant_env.emplace(env.radiance, sphere);
    lights.push_back({LightKind::ConstantEnvironment, 0});
    return;
  }
  if (!env.image || env.image->empty()) throw InputError(where, "environment map has no pixels");
  for (float v : env.image->values())
    if (!std::isfinite(v) || v < 0)
      throw InputError(where, format("environment map has a negative or non-finite value {}", v));
  if (!is_rotation(env.world_from_env))
    throw InputError(where, format("environment transform is not a rotation: {}",
                                   env.world_from_env.to_string()));
  image_env.emplace(env, sphere);
  lights.push_back({LightKind::ImageEnvironment, 0});
}

void LightSet::Impl::build_choice(const Scene& scene) {
  power.reserve(lights.size());
  std::vector<float> weights;
  weights.reserve(lights.size());
  for (const Ref& r : lights) {
    Rgb p(0.f);
    switch (r.kind) {
      case LightKind::Area:
        p = area[r.index].power();
        break;
      case LightKind::Point:
        p = points[r.index].power();
        break;
      case LightKind::Spot:
        p = spots[r.index].power();
        break;
      case LightKind::Directional:
        p = directionals[r.index].power();
        break;
      case LightKind::ConstantEnvironment:
        p = constant_env->power();
        break;
      case LightKind::ImageEnvironment:
        p = image_env->power();
        break;
    }
    const float w = power_weight(p);
    // Only absurd magnitudes get here (radiance near FLT_MAX, a scene radius beyond 1e18).
    if (!std::isfinite(w))
      throw InputError(scene.source, format("the power of {} light {} overflows a float: {}",
                                            nrlab::to_string(r.kind), power.size(), p));
    power.push_back(p);
    weights.push_back(w);
  }
  if (!weights.empty()) choice = AliasTable(weights);
}

// --- LightSet --------------------------------------------------------------------------------

LightSet::LightSet(const Scene& scene) : m_impl(std::make_unique<Impl>()) {
  Impl& im = *m_impl;
  im.sphere = scene_sphere(scene);
  im.build_area_lights(scene);
  im.build_analytic_lights(scene);
  im.build_environment(scene);
  im.build_choice(scene);
}

LightSet::~LightSet() = default;
LightSet::LightSet(LightSet&&) noexcept = default;
LightSet& LightSet::operator=(LightSet&&) noexcept = default;

size_t LightSet::size() const {
  return m_impl->lights.size();
}

LightKind LightSet::kind(size_t light) const {
  return m_impl->ref(light).kind;
}

size_t LightSet::area_light_count() const {
  return m_impl->area.size();
}

Rgb LightSet::power(size_t light) const {
  NR_CHECK(light, <, m_impl->power.size());
  return m_impl->power[light];
}

std::optional<std::pair<size_t, float>> LightSet::choose(float u) const {
  if (empty()) return std::nullopt;
  const auto [index, pmf] = m_impl->choice.sample(u);
  // A light whose share of the power underflows a float (a ratio below 1e-38) is never chosen.
  if (!(pmf > 0)) return std::nullopt;
  return std::make_pair(static_cast<size_t>(index), pmf);
}

float LightSet::choice_pmf(size_t light) const {
  NR_CHECK(light, <, size());
  return m_impl->choice.pmf(static_cast<int>(light));
}

std::optional<LightLiSample> LightSet::Impl::sample_li(size_t light, const LightSampleContext& ctx,
                                                       const Vec2f& u, bool& nan) const {
  const Ref& r = ref(light);
  // Initialized from the light's own result (no copy of the sample into a second optional).
  std::optional<LightLiSample> s = [&]() -> std::optional<LightLiSample> {
    switch (r.kind) {
      case LightKind::Area:
        return area[r.index].sample_li(ctx, u);
      case LightKind::Point:
        return points[r.index].sample_li(ctx);
      case LightKind::Spot:
        return spots[r.index].sample_li(ctx);
      case LightKind::Directional:
        return directionals[r.index].sample_li(ctx);
      case LightKind::ConstantEnvironment:
        return constant_env->sample_li(ctx, u);
      case LightKind::ImageEnvironment:
        return image_env->sample_li(ctx, u);
    }
    return std::nullopt;
  }();
  // The last line of defence: a NaN or infinite sample (a bug or degenerate input, e.g. a NaN
  // shading point) is counted and dropped rather than poisoning a pixel.
  if (s && !(is_finite(s->L) && is_finite(s->wi) && is_finite(s->p_light) &&
             std::isfinite(s->pdf) && s->pdf > 0)) {
    nan = true;
    s.reset();
  }
  if (s && is_black(s->L)) s.reset();
  return s;
}

std::optional<LightLiSample> LightSet::sample_li(size_t light, const LightSampleContext& ctx,
                                                 const Vec2f& u) const {
  bool nan = false;
  std::optional<LightLiSample> s = m_impl->sample_li(light, ctx, u, nan);
  t_counts.count(s.has_value(), nan);
  return s;
}

void LightSet::count_choice(const LightChoice& choice) {
  if (choice.light >= 0) t_counts.count(choice.sample.has_value(), choice.nan);
}

#ifdef __AVX2__
// The vector lanes repeat AliasTable::sample(), AreaLight::sample_li() and the checks of
// Impl::sample_li() operation for operation, so each lane rounds as the scalar code does:
// this file and area_light.cpp are compiled without floating-point contraction (no fused
// multiply-adds that one side would form and the other not; core/CMakeLists.txt).
void LightSet::Impl::choose_and_sample8(const LightSampleContext* ctx, const float* u_light,
                                        const float* u_point_x, const float* u_point_y,
                                        const uint8_t* active, size_t lanes,
                                        LightChoice* out) const {
  static_assert(sizeof(AliasTable::Bin) == 12 && offsetof(AliasTable::Bin, keep) == 0 &&
                offsetof(AliasTable::Bin, pmf) == 4 && offsetof(AliasTable::Bin, alias) == 8);
  static_assert(sizeof(PackedArea) == 18 * sizeof(float));
  static_assert(sizeof(LightSampleContext) == 9 * sizeof(float));
  // The lanes that are on: active and below `lanes`; the others read nothing and give zeros.
  const int on = lanes8::active_bits(active, lanes);
  if (!on) return;
  const __m256 zero = _mm256_setzero_ps();
  const __m256i izero = _mm256_setzero_si256();
  const __m256i on_mask = lanes8::mask(on);
  const __m256i ctx_row = lanes8::strided(9);
  auto ctx_p = [&](int c) {
    return _mm256_mask_i32gather_ps(zero, &ctx->p.x + c, ctx_row, _mm256_castsi256_ps(on_mask), 4);
  };

  // AliasTable::sample(): bin, keep or alias, probability; chosen when pmf > 0.
  const std::span<const AliasTable::Bin> bins = choice.bins();
  const float* bin_f = reinterpret_cast<const float*>(bins.data());
  const int* bin_i = reinterpret_cast<const int*>(bins.data());
  const int n_bins = static_cast<int>(bins.size());
  const __m256 scaled =
      _mm256_mul_ps(_mm256_maskload_ps(u_light, on_mask), _mm256_set1_ps(static_cast<float>(n_bins)));
  // Clamped to [0, n - 1] (u in [0, 1) only needs the upper clamp, as sample() has).
  const __m256i bin = _mm256_max_epi32(
      izero, _mm256_min_epi32(_mm256_cvttps_epi32(scaled), _mm256_set1_epi32(n_bins - 1)));
  const __m256i bin_off = _mm256_mullo_epi32(bin, _mm256_set1_epi32(3));
  const __m256 keep = _mm256_i32gather_ps(bin_f, bin_off, 4);
  const __m256i alias = _mm256_i32gather_epi32(bin_i + 2, bin_off, 4);
  const __m256 keep_own = _mm256_cmp_ps(_mm256_sub_ps(scaled, _mm256_cvtepi32_ps(bin)), keep, _CMP_LT_OQ);
  const __m256i index = _mm256_blendv_epi8(alias, bin, _mm256_castps_si256(keep_own));
  const __m256 pmf = _mm256_i32gather_ps(bin_f + 1, _mm256_mullo_epi32(index, _mm256_set1_epi32(3)), 4);
  const int chosen = _mm256_movemask_ps(_mm256_cmp_ps(pmf, zero, _CMP_GT_OQ)) & on;

  // The area lights the lanes sample (others go to the scalar code).
  const __m256i is_area = _mm256_cmpgt_epi32(_mm256_set1_epi32(static_cast<int>(packed.size())), index);
  const __m256i light = _mm256_and_si256(index, is_area);  // a valid row for every lane
  const __m256i row = _mm256_mullo_epi32(light, _mm256_set1_epi32(18));
  const float* pf = reinterpret_cast<const float*>(packed.data());
  const int* pi = reinterpret_cast<const int*>(packed.data());
  auto field = [&](int f) { return _mm256_i32gather_ps(pf + f, row, 4); };
  const __m256i lanes_ok = _mm256_and_si256(is_area, _mm256_i32gather_epi32(pi + 16, row, 4));
  int vector = chosen & _mm256_movemask_ps(_mm256_castsi256_ps(_mm256_cmpgt_epi32(lanes_ok, izero)));

  // AreaLight::sample_li(): a uniform point of the triangle (square_to_uniform_triangle()).
  const __m256 ux = _mm256_maskload_ps(u_point_x, on_mask), uy = _mm256_maskload_ps(u_point_y, on_mask);
  const __m256 half = _mm256_set1_ps(0.5f);
  const __m256 h0 = _mm256_mul_ps(half, ux), h1 = _mm256_mul_ps(half, uy);
  const __m256 above = _mm256_cmp_ps(uy, ux, _CMP_GT_OQ);
  const __m256 b0 = _mm256_blendv_ps(_mm256_sub_ps(ux, h1), h0, above);
  const __m256 b1 = _mm256_blendv_ps(h1, _mm256_sub_ps(uy, h0), above);
  const __m256 b2 = _mm256_max_ps(_mm256_sub_ps(_mm256_sub_ps(_mm256_set1_ps(1.f), b0), b1), zero);
  auto corner_mix = [&](int c) {
    return _mm256_add_ps(_mm256_add_ps(_mm256_mul_ps(field(c), b0), _mm256_mul_ps(field(3 + c), b1)),
                         _mm256_mul_ps(field(6 + c), b2));
  };
  const __m256 px = corner_mix(0), py = corner_mix(1), pz = corner_mix(2);
  // direction_to(): the float path where the squared distance is well inside float's range.
  const __m256 dx = _mm256_sub_ps(px, ctx_p(0));
  const __m256 dy = _mm256_sub_ps(py, ctx_p(1));
  const __m256 dz = _mm256_sub_ps(pz, ctx_p(2));
  const __m256 len2 =
      _mm256_add_ps(_mm256_add_ps(_mm256_mul_ps(dx, dx), _mm256_mul_ps(dy, dy)), _mm256_mul_ps(dz, dz));
  vector &= _mm256_movemask_ps(_mm256_and_ps(_mm256_cmp_ps(len2, _mm256_set1_ps(1e-30f), _CMP_GT_OQ),
                                             _mm256_cmp_ps(len2, _mm256_set1_ps(1e30f), _CMP_LT_OQ)));
  const __m256 len = _mm256_sqrt_ps(len2);
  const __m256 inv = _mm256_div_ps(_mm256_set1_ps(1.f), len);
  const __m256 wx = _mm256_mul_ps(dx, inv), wy = _mm256_mul_ps(dy, inv), wz = _mm256_mul_ps(dz, inv);
  // The emitting side, the solid-angle density.
  const __m256 sign = _mm256_set1_ps(-0.f);
  const __m256 cos_light = _mm256_xor_ps(
      sign, _mm256_add_ps(_mm256_add_ps(_mm256_mul_ps(field(9), wx), _mm256_mul_ps(field(10), wy)),
                          _mm256_mul_ps(field(11), wz)));
  const __m256 two_sided =
      _mm256_castsi256_ps(_mm256_cmpgt_epi32(_mm256_i32gather_epi32(pi + 17, row, 4), izero));
  const __m256 side_ok = _mm256_or_ps(two_sided, _mm256_cmp_ps(cos_light, zero, _CMP_GT_OQ));
  const __m256 pdf = _mm256_div_ps(len2, _mm256_mul_ps(_mm256_andnot_ps(sign, cos_light), field(12)));
  const __m256 inf = _mm256_set1_ps(kInfinity);
  auto finite = [&](__m256 v) { return _mm256_cmp_ps(_mm256_andnot_ps(sign, v), inf, _CMP_LT_OQ); };
  const __m256 pdf_ok = _mm256_and_ps(finite(pdf), _mm256_cmp_ps(pdf, zero, _CMP_GT_OQ));
  const int valid = _mm256_movemask_ps(_mm256_and_ps(side_ok, pdf_ok));
  // Impl::sample_li()'s checks (the radiance is finite and not black: lanes_ok).
  const int all_finite = _mm256_movemask_ps(_mm256_and_ps(
      _mm256_and_ps(_mm256_and_ps(finite(wx), finite(wy)), _mm256_and_ps(finite(wz), finite(px))),
      _mm256_and_ps(finite(py), finite(pz))));

  alignas(32) float o_pmf[8], o_wx[8], o_wy[8], o_wz[8], o_px[8], o_py[8], o_pz[8], o_pdf[8], o_len[8];
  alignas(32) int o_light[8];
  _mm256_store_si256(reinterpret_cast<__m256i*>(o_light), index);
  _mm256_store_ps(o_pmf, pmf);
  _mm256_store_ps(o_wx, wx);
  _mm256_store_ps(o_wy, wy);
  _mm256_store_ps(o_wz, wz);
  _mm256_store_ps(o_px, px);
  _mm256_store_ps(o_py, py);
  _mm256_store_ps(o_pz, pz);
  _mm256_store_ps(o_pdf, pdf);
  _mm256_store_ps(o_len, len);
  // Each field written once (a default-built record copied over them made the CPU reload
  // the fresh stores in other widths: a store-forwarding stall per lane).
  for (size_t k = 0; k < 8; ++k) {
    if (!(on >> k & 1)) continue;
    LightChoice& c = out[k];
    c.nan = false;
    if (!(chosen >> k & 1)) {
      c.light = -1;
      c.pmf = 0.f;
      c.sample.reset();
      continue;
    }
    c.light = o_light[k];
    c.pmf = o_pmf[k];
    if (!(vector >> k & 1)) {
      // Another kind of light, a textured one, or a distance for the double-precision path.
      c.sample = sample_li(static_cast<size_t>(o_light[k]), ctx[k], {u_point_x[k], u_point_y[k]},
                           c.nan);
      continue;
    }
    if (!(valid >> k & all_finite >> k & 1)) {
      c.nan = valid >> k & 1;  // a sample with a non-finite direction or point is dropped
      c.sample.reset();
      continue;
    }
    const PackedArea& a = packed[static_cast<size_t>(o_light[k])];
    LightLiSample& ls = c.sample.emplace();
    ls.L = Rgb(a.L[0], a.L[1], a.L[2]);
    ls.wi = Vec3f(o_wx[k], o_wy[k], o_wz[k]);
    ls.pdf = o_pdf[k];
    ls.p_light = Vec3f(o_px[k], o_py[k], o_pz[k]);
    ls.distance = o_len[k];
    ls.n_light = Vec3f(a.n[0], a.n[1], a.n[2]);
  }
}
#endif

void LightSet::choose_and_sample(size_t n, const LightSampleContext* ctx, const float* u_light,
                                 const float* u_point_x, const float* u_point_y,
                                 const uint8_t* active, LightChoice* out) const {
  const Impl& im = *m_impl;
  size_t i = 0;
#ifdef __AVX2__
  if (!im.packed.empty())
    for (; i < n; i += 8)
      im.choose_and_sample8(ctx + i, u_light + i, u_point_x + i, u_point_y + i, active + i,
                            std::min<size_t>(8, n - i), out + i);
#endif
  for (; i < n; ++i) {
    if (!active[i]) continue;
    LightChoice& c = out[i];
    c = LightChoice{};
    if (auto chosen = choose(u_light[i])) {
      c.light = static_cast<int64_t>(chosen->first);
      c.pmf = chosen->second;
      c.sample = im.sample_li(chosen->first, ctx[i], {u_point_x[i], u_point_y[i]}, c.nan);
    }
  }
}

float LightSet::pdf_li(size_t light, const LightSampleContext& ctx, const Vec3f& wi,
                       const Vec3f& p_light, const Vec3f& /*n_light*/) const {
  const Impl& im = *m_impl;
  const Impl::Ref& r = im.ref(light);
  switch (r.kind) {
    case LightKind::Area:
      return im.area[r.index].pdf_li(ctx, p_light);
    case LightKind::ConstantEnvironment:
    case LightKind::ImageEnvironment:
      return environment_pdf(wi);
    case LightKind::Point:
    case LightKind::Spot:
    case LightKind::Directional:
      return 0.f;
  }
  return 0.f;
}

int64_t LightSet::area_light_index(uint32_t instance, uint32_t triangle) const {
  const Impl& im = *m_impl;
  if (instance >= im.instances.size()) return -1;
  const Impl::InstanceLights& il = im.instances[instance];
  if (il.first < 0 || triangle >= il.triangles) return -1;
  if (il.local.empty()) return il.first + triangle;
  const int32_t local = il.local[triangle];
  return local < 0 ? -1 : il.first + local;
}

Rgb LightSet::area_radiance(size_t light, const Vec3f& /*n_light*/, const Vec2f& uv,
                            const Vec3f& w) const {
  const Impl::Ref& r = m_impl->ref(light);
  NR_CHECK_MSG(r.kind == LightKind::Area, "area_radiance() of {} light {}",
               nrlab::to_string(r.kind), light);
  return m_impl->area[r.index].radiance(uv, w);
}

int64_t LightSet::environment_index() const {
  return m_impl->environment;
}

Rgb LightSet::environment_radiance(const Vec3f& d) const {
  const Impl& im = *m_impl;
  if (im.constant_env) return im.constant_env->radiance();
  if (im.image_env) return im.image_env->radiance(d);
  return Rgb(0.f);
}

float LightSet::environment_pdf(const Vec3f& d) const {
  const Impl& im = *m_impl;
  if (im.constant_env) return im.constant_env->pdf();
  if (im.image_env) return im.image_env->pdf(d);
  return 0.f;
}

std::string LightSet::to_string() const {
  const Impl& im = *m_impl;
  // Total power per kind, in the order of LightKind.
  constexpr int kKinds = 6;
  Vec3d total[kKinds] = {};
  size_t count[kKinds] = {};
  for (size_t i = 0; i < im.lights.size(); ++i) {
    const auto k = static_cast<size_t>(im.lights[i].kind);
    total[k] += Vec3d(im.power[i]);
    ++count[k];
  }
  std::string s = format("LightSet[{} lights", size());
  for (size_t k = 0; k < kKinds; ++k)
    if (count[k] > 0)
      s += format(", {} {}: {} W", count[k], nrlab::to_string(static_cast<LightKind>(k)),
                  Rgb(total[k]));
  return s + "]";
}

void LightSet::flush_thread_counters() {
  t_counts.flush();
}

}  // namespace nrlab
