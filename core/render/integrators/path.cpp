// The ground-truth path tracer (pbrt-v4's PathIntegrator): next-event estimation with multiple
// importance sampling (power heuristic, beta = 2) between light and BSDF sampling, Russian
// roulette after depth 3 with survival from the throughput capped at 0.95, and a maximum
// depth. `direct` is the same estimator with max_depth 1.
//
// Simulate only what the scene calls for: the estimator (path_bounce) is compiled once per
// combination of five switches (area lights, delta lights, environment, specular lobes,
// refraction), and prepare() picks the instance that analyze_effects() asks for, once per
// render. A disabled switch removes its code from the loop entirely; the refraction switch's
// work is counted in refraction_events so tests can see that it never runs.
//
// Two drivers share that one per-bounce step: path_li traces one path at a time, and the
// wavefront path_li_batch (what the renderer uses, render.batch paths at a time) hands every
// bounce's rays and then its shadow rays to Embree as one batch, which keeps Embree's code and
// data hot and lets it trace 16-wide packets. With the sobol sampler it also makes each chunk
// of paths' surface interactions, light samples and (for untextured Lambertian materials) BSDF
// frames, evaluations and samples ahead of their bounces, eight points per AVX2 instruction
// (LightSet::choose_and_sample(), MaterialBxdfs::diffuse_ahead(): bit for bit the scalar
// calls, this file being compiled without FMA contraction like theirs). Both drivers give the
// same bits. What each of these gained is measured in docs/measurements.md.
#include <array>
#include <cmath>
#include <optional>
#include <span>
#include <type_traits>
#include <typeinfo>

#include "core/accel/embree_scene.h"
#include "core/accel/interaction.h"
#include "core/base/check.h"
#include "core/base/format.h"
#include "core/base/log.h"
#include "core/base/strings.h"
#include "core/bsdf/bsdf.h"
#include "core/bsdf/material_bxdfs.h"
#include "core/config/config.h"
#include "core/lights/light.h"
#include "core/render/effects.h"
#include "core/render/integrator.h"
#include "core/sampling/sampler.h"
#include "core/sampling/samplers.h"
#include "core/scene/scene.h"

namespace nrlab {

namespace {

enum : uint32_t {
  kArea = 1,
  kDelta = 2,
  kEnv = 4,
  kSpecular = 8,
  kRefraction = 16,
  kAllFeatures = 31,
};

/// Power heuristic with beta = 2 (Veach 1997), for one sample of each strategy.
inline float power_heuristic(float f_pdf, float g_pdf) {
  float f = f_pdf * f_pdf, g = g_pdf * g_pdf;
  if (std::isinf(f)) return 1.f;  // a delta-like density always wins
  return f + g > 0 ? f / (f + g) : 0.f;
}

/// Which estimators of direct light contribute: both with MIS (the default), or one alone (for
/// tests that check the three agree, and for comparisons).
enum class Strategy { Mis, Light, Bsdf };

struct PathOptions {
  Strategy strategy = Strategy::Mis;
  int max_depth = 16;  ///< maximum number of scattering events (1 = direct lighting)
  int rr_depth = 3;    ///< Russian roulette starts after this many bounces
  float rr_max_survival = 0.95f;
  bool caustics = true;  ///< runtime switch: emission reached via diffuse -> specular chains
  bool visible_emitters = true;
};

/// One path between bounces.
struct PathState {
  Rgb L{0.f}, beta{1.f};
  float eta_scale = 1.f;         // product of eta^2 over refractions (for Russian roulette)
  bool specular_bounce = false;  // the last bounce sampled a delta lobe
  bool after_diffuse = false;    // a non-specular bounce happened (for the caustics switch)
  float prev_bsdf_pdf = 0.f;     // solid-angle pdf of the last BSDF sample, for MIS on emitters
  LightSampleContext prev_ctx;
  Ray ray;                       // the ray to trace next
  int depth = 0;
  float alpha = 0.f;             // coverage: the camera ray hit geometry
};

/// A shadow ray of next-event estimation: its contribution counts when it is unoccluded.
struct ShadowTest {
  Ray ray;
  Rgb contribution;
};

/// What the wavefront made ahead for one path's bounce (path_li_batch): the surface
/// interaction of its hit, the light's choice and sample when the bounce may sample a light,
/// and the BSDF's parts for the common materials: the same bits path_bounce's own calls give.
struct BounceAhead {
  const SurfaceInteraction* si;
  const LightChoice* light;  ///< null: path_bounce chooses and samples itself
  const BsdfAhead* bsdf;     ///< null: path_bounce builds the BSDF itself
};

/// One bounce of one path, given what its ray found (`hit`, or nothing): adds the emission
/// seen, and unless the path ends there, samples a light (setting `shadow` when that sample
/// needs a shadow ray; the caller traces it and adds the contribution when unoccluded) and the
/// next direction (s.ray). Returns false when the path has ended (a pending shadow test still
/// counts). Draws come from `sampler` in a fixed order per bounce, so the scalar loop
/// (path_li) and the wavefront (path_li_batch), which trace the same rays in another order,
/// give the same image.
///
/// Compiled once per combination of the feature bits F (see the file comment) and sampler
/// type: SamplerT = SobolSampler (final, inline draws) or the Sampler interface. `ahead`: what
/// the wavefront made for this bounce, or null (the one-path loop) to compute it all here.
template <uint32_t F, class SamplerT>
bool path_bounce(const PathOptions& o, const MaterialBxdfs& bxdfs, PathState& s,
                 const std::optional<Hit>& hit, SamplerT& sampler, const RenderContext& ctx,
                 IntegratorCounters& counters, std::optional<ShadowTest>& shadow,
                 const BounceAhead* ahead = nullptr) {
  constexpr bool kHasArea = (F & kArea) != 0;
  constexpr bool kHasDelta = (F & kDelta) != 0;
  constexpr bool kHasEnv = (F & kEnv) != 0;
  constexpr bool kHasSpecular = (F & kSpecular) != 0;
  constexpr bool kHasRefraction = (F & kRefraction) != 0;
  constexpr bool kHasLights = kHasArea || kHasDelta || kHasEnv;
  const LightSet& lights = *ctx.lights;
  const int depth = s.depth;

  // MIS weights of the two estimators of direct light; with one strategy alone, that one
  // gets weight 1 and the other 0 (still unbiased: each alone covers every non-delta light).
  auto weight_bsdf = [&](float bsdf_pdf, float light_pdf) {
    return o.strategy == Strategy::Mis ? power_heuristic(bsdf_pdf, light_pdf)
                                       : (o.strategy == Strategy::Bsdf ? 1.f : 0.f);
  };
  auto weight_light = [&](float light_pdf, float bsdf_pdf) {
    return o.strategy == Strategy::Mis ? power_heuristic(light_pdf, bsdf_pdf)
                                       : (o.strategy == Strategy::Light ? 1.f : 0.f);
  };

  // --- What the ray found ------------------------------------------------------------------
  if (depth > 0) ++counters.secondary_rays;
  // Emitted light is added without MIS for camera rays and after delta bounces (light
  // sampling cannot produce those directions), except that the caustics switch drops light
  // reached through specular chains after a diffuse bounce.
  const bool unweighted = depth == 0 || (kHasSpecular && s.specular_bounce);
  const bool count_emission = (depth > 0 || o.visible_emitters) &&
                              !(kHasSpecular && s.specular_bounce && s.after_diffuse && !o.caustics);
  const Ray& ray = s.ray;

  if (!hit) {
    if constexpr (kHasEnv) {
      Vec3f d = normalize(ray.d);
      Rgb le = lights.environment_radiance(d);
      if (count_emission && max_component(le) > 0) {
        ++counters.emitter_hits;
        if (unweighted) {
          s.L += s.beta * le;
        } else {
          int64_t env = lights.environment_index();
          float light_pdf = lights.choice_pmf(static_cast<size_t>(env)) * lights.environment_pdf(d);
          s.L += s.beta * le * weight_bsdf(s.prev_bsdf_pdf, light_pdf);
        }
      }
    }
    return false;
  }
  std::optional<SurfaceInteraction> own_si;
  const SurfaceInteraction& si = ahead ? *ahead->si : own_si.emplace(ctx.accel.interaction(ray, *hit));
  if (depth == 0) s.alpha = 1.f;

  // --- Emission of a hit area light ----------------------------------------------------------
  if constexpr (kHasArea) {
    int64_t light = lights.area_light_index(si.instance, si.triangle);
    if (light >= 0 && count_emission) {
      Rgb le = lights.area_radiance(static_cast<size_t>(light), si.n, si.uv, si.wo);
      if (max_component(le) > 0) {
        ++counters.emitter_hits;
        if (unweighted) {
          s.L += s.beta * le;
        } else {
          float light_pdf =
              lights.choice_pmf(static_cast<size_t>(light)) *
              lights.pdf_li(static_cast<size_t>(light), s.prev_ctx, normalize(ray.d), si.p, si.n);
          s.L += s.beta * le * weight_bsdf(s.prev_bsdf_pdf, light_pdf);
        }
      }
    }
  }
  if (depth >= o.max_depth) return false;

  // --- Scatter -------------------------------------------------------------------------------
  const BsdfAhead* made_bsdf = ahead ? ahead->bsdf : nullptr;
  std::optional<Bsdf> own_bsdf;
  if (!made_bsdf) own_bsdf.emplace(bxdfs.bsdf(si));
  const Vec3f wo = si.wo;
  const Vec3f ns = made_bsdf ? made_bsdf->ns : own_bsdf->shading_frame().n;
  ++counters.bounces;

  // Next-event estimation: one light chosen by power, MIS-weighted against BSDF sampling.
  if constexpr (kHasLights) {
    const float u_light = sampler.get_1d();
    const Vec2f u_point = sampler.get_2d();
    if ((made_bsdf ? made_bsdf->non_specular : own_bsdf->has_non_specular()) &&
        o.strategy != Strategy::Bsdf) {
      const LightChoice* made = ahead ? ahead->light : nullptr;
      std::optional<std::pair<size_t, float>> chosen;
      if (!made)
        chosen = lights.choose(u_light);
      else if (made->light >= 0)
        chosen.emplace(static_cast<size_t>(made->light), made->pmf);
      if (chosen) {
        auto [light, pmf] = *chosen;
        ++counters.light_samples;
        std::optional<LightLiSample> own_ls;
        if (made)
          LightSet::count_choice(*made);
        else
          own_ls = lights.sample_li(light, {si.p, si.n, si.p_error}, u_point);
        if (const std::optional<LightLiSample>& ls = made ? made->sample : own_ls;
            ls && ls->pdf > 0 && max_component(ls->L) > 0) {
          const Bsdf::Eval e = made_bsdf ? made_bsdf->eval : own_bsdf->eval(wo, ls->wi);
          Rgb f = e.f * std::fabs(dot(ls->wi, ns));
          if (max_component(f) > 0) {
            Ray shadow_ray =
                std::isinf(ls->distance) ? spawn_ray(si, ls->wi) : spawn_ray_to(si, ls->p_light);
            if (ctx.ray_log) ctx.ray_log->occluded.push_back(shadow_ray);
            ++counters.secondary_rays;
            ++counters.shadow_rays;
            const Rgb contribution =
                ls->delta ? s.beta * f * ls->L / pmf
                          : s.beta * f * ls->L * (weight_light(pmf * ls->pdf, e.pdf) / (pmf * ls->pdf));
            shadow = ShadowTest{shadow_ray, contribution};
          }
        }
      }
    }
  }

  // BSDF sampling: the next direction.
  const float u_lobe = sampler.get_1d();
  const Vec2f u_dir = sampler.get_2d();
  std::optional<BsdfSample> own_bs;
  if (!made_bsdf) own_bs = own_bsdf->sample(wo, u_lobe, u_dir);
  const std::optional<BsdfSample>& bs = made_bsdf ? made_bsdf->sample : own_bs;
  if (!bs || !(bs->pdf > 0) || max_component(bs->f) <= 0) {
    ++counters.bsdf_failures;
    return false;
  }
  s.beta *= bs->f * (std::fabs(dot(bs->wi, ns)) / bs->pdf);
  if constexpr (kHasSpecular) {
    s.specular_bounce = bs->specular();
    if (!s.specular_bounce) s.after_diffuse = true;
  } else {
    s.after_diffuse = true;
  }
  s.prev_bsdf_pdf = bs->specular() ? INFINITY : bs->pdf;
  if constexpr (kHasRefraction) {
    ++counters.refraction_checks;
    if (bs->transmission()) {
      ++counters.refraction_events;
      s.eta_scale *= bs->eta * bs->eta;
    }
  }
  s.prev_ctx = {si.p, si.n, si.p_error};
  s.ray = spawn_ray(si, bs->wi);
  if (ctx.ray_log) ctx.ray_log->intersect.push_back(s.ray);
  s.depth = depth + 1;

  // Russian roulette on the throughput (with the radiance scaling of refraction undone, so
  // paths inside glass are not killed for their eta^2 factor).
  const float u_rr = sampler.get_1d();
  if (depth + 1 > o.rr_depth) {
    float survive = std::min(o.rr_max_survival, max_component(s.beta * s.eta_scale));
    if (!(u_rr < survive)) {
      ++counters.rr_terminated;
      return false;
    }
    s.beta /= survive;
  }
  return true;
}

/// One camera path, one ray at a time.
template <uint32_t F, class SamplerT>
LiSample path_li(const PathOptions& o, const MaterialBxdfs& bxdfs, const Ray& camera_ray,
                 SamplerT& sampler, const RenderContext& ctx, IntegratorCounters& counters) {
  if (ctx.ray_log) ctx.ray_log->intersect.push_back(camera_ray);
  ++counters.camera_rays;
  PathState s;
  s.ray = camera_ray;
  std::optional<ShadowTest> shadow;
  for (;;) {
    const bool more = path_bounce<F>(o, bxdfs, s, ctx.accel.intersect(s.ray), sampler, ctx, counters, shadow);
    if (shadow) {
      if (!ctx.accel.occluded(shadow->ray)) s.L += shadow->contribution;
      shadow.reset();
    }
    if (!more) break;
  }
  return {s.L, s.alpha};
}

/// The draws of one bounce, made ahead (see path_li_batch): get_1d() and get_2d() hand them
/// out in the order path_bounce asks for them. The batch stores coordinate c of every path's
/// draws together: this path's are `stride` apart.
struct PredrawnSampler {
  const float* values;
  size_t stride;
  float get_1d() {
    const float v = *values;
    values += stride;
    return v;
  }
  Vec2f get_2d() {
    const Vec2f v(values[0], values[stride]);
    values += 2 * stride;
    return v;
  }
};

/// Dimensions one bounce of a path that goes on draws: light choice (1) and point (2) when the
/// scene has lights, BSDF lobe (1) and direction (2), Russian roulette (1).
template <uint32_t F>
constexpr int kBounceDimensions = (F & (kArea | kDelta | kEnv)) != 0 ? 7 : 4;

/// Per-thread buffers of the wavefront, reused across batches.
struct WavefrontScratch {
  std::vector<PathState> paths;
  std::vector<uint32_t> active, next;
  std::vector<Ray> rays, shadow_rays;
  std::vector<std::optional<Hit>> hits;
  std::vector<uint32_t> shadow_owner;
  std::vector<Rgb> shadow_contribution;
  std::vector<uint8_t> occluded;
  std::vector<float> draws;  ///< kBounceDimensions values per live path (sobol), by coordinate
  // One chunk of a bounce's paths made ahead (path_li_batch): interactions, light samples,
  // BSDF parts.
  std::vector<SurfaceInteraction> si;
  std::vector<LightSampleContext> light_ctx;
  std::vector<LightChoice> light;
  std::vector<uint8_t> wants_light;
  std::vector<BsdfAhead> bsdf;
  std::vector<uint8_t> wants_bsdf, has_light_wi;
  std::vector<Vec3f> light_wi;
};

/// Paths per chunk whose interactions, light samples and BSDF parts are made ahead of their
/// bounces: the records stay in the L1 cache until the bounces read them.
constexpr size_t kAheadChunk = 64;
thread_local WavefrontScratch t_wavefront;

/// The draws path_bounce makes, in its order: with lights a 1D draw (light choice), 2D (light
/// point), 1D (BSDF lobe), 2D (direction), 1D (Russian roulette); without, the last three.
constexpr std::array<int, 5> kBounceDrawsLights = {1, 2, 1, 2, 1};
constexpr std::array<int, 3> kBounceDrawsNoLights = {1, 2, 1};

/// The bounce's draws of every live path, made in one pass before shading (independent hash
/// chains the CPU overlaps, eight paths per AVX-512 step) instead of one at a time inside the
/// shading code, each waiting on the last. Coordinate c of live path k goes to
/// draws[c * active.size() + k].
template <uint32_t F>
void predraw_bounce(std::span<const uint32_t> active, std::span<Sampler* const> samplers,
                    std::vector<float>& draws) {
  draws.resize(active.size() * kBounceDimensions<F>);
  if constexpr (kBounceDimensions<F> == 7)
    SobolSampler::draw_ahead(samplers, active, kBounceDrawsLights, draws.data(), active.size());
  else
    SobolSampler::draw_ahead(samplers, active, kBounceDrawsNoLights, draws.data(), active.size());
}

/// A batch of camera paths traced in waves: every live path's ray of one bounce goes to Embree
/// as one batch (coherent for the camera rays), then every path shades its hit, then the
/// bounce's shadow rays go as one batch. Each path draws from its own sampler in the order of
/// path_bounce, and adds its terms in the same order as path_li, so both give the same result.
template <uint32_t F, class SamplerT>
void path_li_batch(const PathOptions& o, const MaterialBxdfs& bxdfs, std::span<const Ray> camera_rays,
                   std::span<Sampler* const> samplers, const RenderContext& ctx,
                   IntegratorCounters& counters, std::span<LiSample> out) {
  WavefrontScratch& w = t_wavefront;
  const size_t n = camera_rays.size();
  w.paths.assign(n, PathState{});
  w.active.resize(n);
  for (size_t i = 0; i < n; ++i) {
    w.paths[i].ray = camera_rays[i];
    w.active[i] = static_cast<uint32_t>(i);
    if (ctx.ray_log) ctx.ray_log->intersect.push_back(camera_rays[i]);
  }
  counters.camera_rays += static_cast<int64_t>(n);
  for (bool camera = true; !w.active.empty(); camera = false) {
    const size_t m = w.active.size();
    w.rays.resize(m);
    w.hits.resize(m);
    for (size_t k = 0; k < m; ++k) w.rays[k] = w.paths[w.active[k]].ray;
    ctx.accel.intersect(w.rays, w.hits, /*coherent=*/camera);
    w.next.clear();
    w.shadow_rays.clear();
    w.shadow_owner.clear();
    w.shadow_contribution.clear();
    constexpr bool kPredraw = std::is_same_v<SamplerT, SobolSampler>;
    auto bounce_done = [&](uint32_t i, bool more, const std::optional<ShadowTest>& shadow) {
      if (shadow) {
        w.shadow_rays.push_back(shadow->ray);
        w.shadow_owner.push_back(i);
        w.shadow_contribution.push_back(shadow->contribution);
      }
      if (more) w.next.push_back(i);
    };
    if constexpr (kPredraw) {
      predraw_bounce<F>(w.active, samplers, w.draws);
      // In chunks: the interactions of the chunk's hits; then (with lights) their light
      // choices and samples in one call that samples area lights eight at a time, from the
      // draws path_bounce would make (coordinates 0, 1, 2 of the bounce); then the BSDF parts
      // of the Lambertian ones, eight at a time, evaluated towards those light samples and
      // sampled with the bounce's direction draws; then the bounces.
      w.si.resize(kAheadChunk);
      w.light_ctx.resize(kAheadChunk);
      w.light.resize(kAheadChunk);
      w.wants_light.resize(kAheadChunk);
      w.bsdf.resize(kAheadChunk);
      w.wants_bsdf.resize(kAheadChunk);
      w.has_light_wi.resize(kAheadChunk);
      w.light_wi.resize(kAheadChunk);
      // The BSDF direction's draws: coordinates 4, 5 of the bounce with lights, else 1, 2.
      constexpr size_t kDirDraw = kBounceDimensions<F> == 7 ? 4 : 1;
      constexpr bool kHasLights = (F & (kArea | kDelta | kEnv)) != 0;
      for (size_t k0 = 0; k0 < m; k0 += kAheadChunk) {
        const size_t kn = std::min(kAheadChunk, m - k0);
        for (size_t j = 0; j < kn; ++j) {
          const std::optional<Hit>& hit = w.hits[k0 + j];
          const PathState& p = w.paths[w.active[k0 + j]];
          w.wants_light[j] = w.wants_bsdf[j] = w.has_light_wi[j] = 0;
          if (!hit) continue;
          const SurfaceInteraction& si = w.si[j] = ctx.accel.interaction(p.ray, *hit);
          w.wants_bsdf[j] = p.depth < o.max_depth;
          if (kHasLights && p.depth < o.max_depth && o.strategy != Strategy::Bsdf) {
            w.light_ctx[j] = {si.p, si.n, si.p_error};
            w.wants_light[j] = 1;
          }
        }
        if constexpr (kHasLights) {
          ctx.lights->choose_and_sample(kn, w.light_ctx.data(), w.draws.data() + k0,
                                        w.draws.data() + m + k0, w.draws.data() + 2 * m + k0,
                                        w.wants_light.data(), w.light.data());
          for (size_t j = 0; j < kn; ++j)
            if (w.wants_light[j] && w.light[j].sample) {
              w.has_light_wi[j] = 1;
              w.light_wi[j] = w.light[j].sample->wi;
            }
        }
        bxdfs.diffuse_ahead(kn, w.si.data(), w.wants_bsdf.data(), w.light_wi.data(),
                            w.has_light_wi.data(), w.draws.data() + kDirDraw * m + k0,
                            w.draws.data() + (kDirDraw + 1) * m + k0, w.bsdf.data());
        for (size_t j = 0; j < kn; ++j) {
          const size_t k = k0 + j;
          const uint32_t i = w.active[k];
          std::optional<ShadowTest> shadow;
          const BounceAhead ahead{&w.si[j], w.wants_light[j] ? &w.light[j] : nullptr,
                                  w.wants_bsdf[j] && w.bsdf[j].made ? &w.bsdf[j] : nullptr};
          // A path that goes on has used exactly this bounce's dimensions; one that ended
          // draws no more.
          PredrawnSampler pre{w.draws.data() + k, m};
          const bool more =
              path_bounce<F>(o, bxdfs, w.paths[i], w.hits[k], pre, ctx, counters, shadow, &ahead);
          static_cast<SobolSampler&>(*samplers[i]).skip_dimensions(kBounceDimensions<F>);
          bounce_done(i, more, shadow);
        }
      }
    } else {
      for (size_t k = 0; k < m; ++k) {
        const uint32_t i = w.active[k];
        std::optional<ShadowTest> shadow;
        const bool more = path_bounce<F>(o, bxdfs, w.paths[i], w.hits[k],
                                         static_cast<SamplerT&>(*samplers[i]), ctx, counters, shadow);
        bounce_done(i, more, shadow);
      }
    }
    if (!w.shadow_rays.empty()) {
      w.occluded.resize(w.shadow_rays.size());
      ctx.accel.occluded(w.shadow_rays, w.occluded, /*coherent=*/false);
      for (size_t j = 0; j < w.shadow_rays.size(); ++j)
        if (!w.occluded[j]) w.paths[w.shadow_owner[j]].L += w.shadow_contribution[j];
    }
    std::swap(w.active, w.next);
  }
  for (size_t i = 0; i < n; ++i) out[i] = {w.paths[i].L, w.paths[i].alpha};
}

template <class SamplerT>
using LiFn = LiSample (*)(const PathOptions&, const MaterialBxdfs&, const Ray&, SamplerT&,
                          const RenderContext&, IntegratorCounters&);

template <class SamplerT, size_t... I>
constexpr std::array<LiFn<SamplerT>, sizeof...(I)> make_table(std::index_sequence<I...>) {
  return {&path_li<static_cast<uint32_t>(I), SamplerT>...};
}
/// Every specialization, indexed by its feature bits: for any sampler, and for the sobol
/// sampler (the default of every render config), whose draws then inline.
constexpr std::array<LiFn<Sampler>, 32> kPathTable =
    make_table<Sampler>(std::make_index_sequence<32>{});
constexpr std::array<LiFn<SobolSampler>, 32> kSobolPathTable =
    make_table<SobolSampler>(std::make_index_sequence<32>{});

/// The same for batches (the samplers' type is the template's, not the signature's).
using BatchFn = void (*)(const PathOptions&, const MaterialBxdfs&, std::span<const Ray>,
                         std::span<Sampler* const>, const RenderContext&, IntegratorCounters&,
                         std::span<LiSample>);
template <class SamplerT, size_t... I>
constexpr std::array<BatchFn, sizeof...(I)> make_batch_table(std::index_sequence<I...>) {
  return {&path_li_batch<static_cast<uint32_t>(I), SamplerT>...};
}
constexpr std::array<BatchFn, 32> kBatchTable = make_batch_table<Sampler>(std::make_index_sequence<32>{});
constexpr std::array<BatchFn, 32> kSobolBatchTable =
    make_batch_table<SobolSampler>(std::make_index_sequence<32>{});

class PathIntegrator : public Integrator {
 public:
  PathIntegrator(const Config& cfg, bool direct_only) : m_direct_only(direct_only) {
    if (direct_only) {
      m_options.max_depth = 1;
    } else {
      m_options.max_depth = cfg.get<int>("max_depth", 16);
      if (m_options.max_depth < 1 || m_options.max_depth > 1024)
        cfg.fail("max_depth", "must be in [1, 1024]");
      m_options.rr_depth = cfg.get<int>("rr_depth", 3);
      if (m_options.rr_depth < 0) cfg.fail("rr_depth", "must be >= 0");
    }
    std::string strategy = cfg.get_choice("strategy", "mis", {"mis", "light", "bsdf"});
    m_options.strategy = strategy == "mis"
                             ? Strategy::Mis
                             : (strategy == "light" ? Strategy::Light : Strategy::Bsdf);
    // Forced effects ("refraction: true"), for ablations and the tests of the analysis.
    Config forced = cfg.child("effects");
    for (const auto& name : forced.keys()) {
      if (std::find(effect_names().begin(), effect_names().end(), name) == effect_names().end())
        forced.fail(name, format("unknown effect '{}'{}; known: {}", name,
                                 did_you_mean(name, effect_names()), join(effect_names(), ", ")));
      m_forced.emplace_back(name, forced.get<bool>(name, true));
    }
  }

  void prepare(const RenderContext& ctx) override {
    m_effects = analyze_effects(ctx.scene, m_options.max_depth);
    for (const auto& [name, on] : m_forced) {
      const std::vector<std::string> enabled = m_effects.enabled();
      bool before = std::find(enabled.begin(), enabled.end(), name) != enabled.end();
      force_effect(m_effects, name, on);
      if (before && !on)
        log_warn("effect '{}' is forced off although the scene needs it: the image is biased",
                 name);
    }
    m_bxdfs = MaterialBxdfs(ctx.scene);
    m_options.caustics = m_effects.caustics;
    m_options.visible_emitters = m_effects.visible_emitters;
    m_li = kPathTable[m_effects.specialization_bits() & kAllFeatures];
    m_li_sobol = kSobolPathTable[m_effects.specialization_bits() & kAllFeatures];
    m_batch = kBatchTable[m_effects.specialization_bits() & kAllFeatures];
    m_batch_sobol = kSobolBatchTable[m_effects.specialization_bits() & kAllFeatures];
  }

  bool needs_lights() const override { return true; }
  const Effects* effects() const override { return &m_effects; }

  LiSample li(const Ray& ray, Sampler& sampler, const RenderContext& ctx,
              IntegratorCounters& counters) const override {
    NR_CHECK_MSG(m_bxdfs.scene() == &ctx.scene, "li() before prepare() on this scene");
    // A type_info comparison per path (a pointer compare for the same type) buys inlined draws.
    if (typeid(sampler) == typeid(SobolSampler))
      return m_li_sobol(m_options, m_bxdfs, ray, static_cast<SobolSampler&>(sampler), ctx,
                        counters);
    return m_li(m_options, m_bxdfs, ray, sampler, ctx, counters);
  }

  void li_batch(std::span<const Ray> rays, std::span<Sampler* const> samplers,
                const RenderContext& ctx, IntegratorCounters& counters,
                std::span<LiSample> out) const override {
    NR_CHECK_MSG(m_bxdfs.scene() == &ctx.scene, "li_batch() before prepare() on this scene");
    NR_CHECK(samplers.size(), ==, rays.size());
    NR_CHECK(out.size(), ==, rays.size());
    if (rays.empty()) return;
    // One sampler type per render (clones of one prototype).
    if (typeid(*samplers[0]) == typeid(SobolSampler))
      m_batch_sobol(m_options, m_bxdfs, rays, samplers, ctx, counters, out);
    else
      m_batch(m_options, m_bxdfs, rays, samplers, ctx, counters, out);
  }
  bool traces_batches() const override { return true; }

  std::string name() const override { return m_direct_only ? "direct" : "path"; }
  std::string to_string() const override {
    const char* strategies[] = {"mis", "light", "bsdf"};
    // The effects are known once prepare() has analysed the scene.
    const std::string effects = m_effects.to_string();
    return format("PathIntegrator(max_depth {}, rr_depth {}, strategy {}{})", m_options.max_depth,
                  m_options.rr_depth, strategies[static_cast<int>(m_options.strategy)],
                  effects.empty() ? "" : ", effects: " + effects);
  }

 private:
  bool m_direct_only;
  PathOptions m_options;
  std::vector<std::pair<std::string, bool>> m_forced;
  Effects m_effects;
  MaterialBxdfs m_bxdfs;  ///< the BxDFs of the untextured materials of the prepared scene
  LiFn<Sampler> m_li = kPathTable[kAllFeatures];
  LiFn<SobolSampler> m_li_sobol = kSobolPathTable[kAllFeatures];
  BatchFn m_batch = kBatchTable[kAllFeatures];
  BatchFn m_batch_sobol = kSobolBatchTable[kAllFeatures];
};

}  // namespace

void register_path_integrators(IntegratorRegistry& registry) {
  registry.add("path",
               "unidirectional path tracing with NEE, MIS and Russian roulette (ground truth)",
               [](const Config& c) { return std::make_unique<PathIntegrator>(c, false); });
  registry.add("direct", "direct lighting only (path tracing with max_depth 1)",
               [](const Config& c) { return std::make_unique<PathIntegrator>(c, true); });
}

}  // namespace nrlab
