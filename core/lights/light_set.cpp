// LightSet: builds every light of a scene, chooses among them by power (pbrt-v4's
// PowerLightSampler) and dispatches per kind. The kinds live in their own files.
#include <atomic>
#include <cmath>

#include "core/base/check.h"
#include "core/base/error.h"
#include "core/base/format.h"
#include "core/base/stats.h"
#include "core/lights/area_light.h"
#include "core/lights/environment_lights.h"
#include "core/lights/light.h"
#include "core/lights/punctual_lights.h"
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

std::optional<LightLiSample> LightSet::sample_li(size_t light, const LightSampleContext& ctx,
                                                 const Vec2f& u) const {
  const Impl& im = *m_impl;
  const Impl::Ref& r = im.ref(light);
  // Initialized from the light's own result (no copy of the sample into a second optional).
  std::optional<LightLiSample> s = [&]() -> std::optional<LightLiSample> {
    switch (r.kind) {
      case LightKind::Area:
        return im.area[r.index].sample_li(ctx, u);
      case LightKind::Point:
        return im.points[r.index].sample_li(ctx);
      case LightKind::Spot:
        return im.spots[r.index].sample_li(ctx);
      case LightKind::Directional:
        return im.directionals[r.index].sample_li(ctx);
      case LightKind::ConstantEnvironment:
        return im.constant_env->sample_li(ctx, u);
      case LightKind::ImageEnvironment:
        return im.image_env->sample_li(ctx, u);
    }
    return std::nullopt;
  }();
  // The last line of defence: a NaN or infinite sample (a bug or degenerate input, e.g. a NaN
  // shading point) is counted and dropped rather than poisoning a pixel.
  bool nan = false;
  if (s && !(is_finite(s->L) && is_finite(s->wi) && is_finite(s->p_light) &&
             std::isfinite(s->pdf) && s->pdf > 0)) {
    nan = true;
    s.reset();
  }
  if (s && is_black(s->L)) s.reset();
  t_counts.count(s.has_value(), nan);
  return s;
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
