// EmbreeScene ray queries: single rays (rtcIntersect1 / rtcOccluded1) and batches, through the
// stream API (rtcIntersect1M / rtcOccluded1M) or 16-wide packets (rtcIntersect16 /
// rtcOccluded16), in parallel over chunks of rays. BatchApi::Auto picks per query (see
// accel_options.h for the measurements).
#include <algorithm>
#include <atomic>

#include "core/accel/embree_scene_impl.h"
#include "core/base/check.h"
#include "core/base/parallel.h"
#include "core/base/stats.h"

namespace nrlab {

namespace {

/// The named counters of this file.
struct AccelCounters {
  Counter& rays = counter("embree.rays");
  Counter& shadow_rays = counter("embree.shadow_rays");
  Counter& invalid_rays = counter("embree.invalid_rays");
  Counter& point_queries = counter("embree.point_queries");
};

/// Set once the counters may be gone: threads that outlive static destruction (the thread
/// pool is joined from a static destructor) then drop their last buffered counts instead of
/// writing to freed counters.
std::atomic<bool> g_counters_gone{false};

/// Destroyed before the counter registry: it is constructed after it (see counters()).
struct CountersGuard {
  ~CountersGuard() { g_counters_gone.store(true); }
};

AccelCounters& counters() {
  static AccelCounters c;      // constructs the registry first...
  static CountersGuard guard;  // ...so this one is destroyed before it
  return c;
}

/// Single-query counts of one thread (see count_single_ray()).
struct ThreadRayCounts {
  static constexpr int64_t kFlushEvery = 256;
  int64_t rays = 0, shadow_rays = 0, invalid = 0, point_queries = 0;

  ~ThreadRayCounts() { flush(); }
  void flush() {
    if (g_counters_gone.load(std::memory_order_relaxed)) return;
    AccelCounters& c = counters();
    if (rays) c.rays.add(rays);
    if (shadow_rays) c.shadow_rays.add(shadow_rays);
    if (invalid) c.invalid_rays.add(invalid);
    if (point_queries) c.point_queries.add(point_queries);
    rays = shadow_rays = invalid = point_queries = 0;
  }
  void add(int64_t& slot, int64_t n = 1) {
    slot += n;
    if (slot >= kFlushEvery) flush();
  }
};

thread_local ThreadRayCounts t_counts;

/// Rays per parallel chunk: large enough for Embree's stream sorting and to amortize the
/// chunk hand-out, small enough to balance two threads on a 512x512 image.
constexpr int64_t kBatchGrain = 1024;

RTCIntersectContext make_context(bool coherent) {
  RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  ctx.flags =
      coherent ? RTC_INTERSECT_CONTEXT_FLAG_COHERENT : RTC_INTERSECT_CONTEXT_FLAG_INCOHERENT;
  return ctx;
}

void init_ray_hit(const Ray& r, RTCRayHit& rh) {
  to_embree_ray(r, rh.ray);
  rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
  rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
}

/// Per-thread scratch for the stream API.
struct StreamScratch {
  std::vector<RTCRayHit> ray_hits;
  std::vector<RTCRay> rays;
  std::vector<uint32_t> index;  ///< position of each traced ray in the batch
};
thread_local StreamScratch t_stream;

}  // namespace

void count_single_ray() {
  t_counts.add(t_counts.rays);
}
void count_single_shadow_ray() {
  t_counts.add(t_counts.shadow_rays);
}
void count_single_invalid_ray() {
  t_counts.add(t_counts.invalid);
}
void count_single_point_query() {
  t_counts.add(t_counts.point_queries);
}
void count_single_rays(int64_t n) {
  t_counts.add(t_counts.rays, n);
}

void EmbreeScene::flush_thread_counters() {
  t_counts.flush();
}

std::optional<Hit> EmbreeScene::intersect(const Ray& ray) const {
  if (!ray_is_traceable(ray)) {
    count_single_invalid_ray();
    return std::nullopt;
  }
  count_single_ray();
  RTCIntersectContext ctx = make_context(false);
  RTCRayHit rh;
  init_ray_hit(ray, rh);
  rtcIntersect1(m_impl->top, &ctx, &rh);
  if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID) return std::nullopt;
  return m_impl->make_hit(rh.ray.tfar, rh.hit.geomID, rh.hit.instID[0], rh.hit.primID, rh.hit.u,
                          rh.hit.v, Vec3f(rh.hit.Ng_x, rh.hit.Ng_y, rh.hit.Ng_z));
}

bool EmbreeScene::occluded(const Ray& ray) const {
  if (!ray_is_traceable(ray)) {
    count_single_invalid_ray();
    return false;
  }
  count_single_shadow_ray();
  RTCIntersectContext ctx = make_context(false);
  RTCRay r;
  to_embree_ray(ray, r);
  rtcOccluded1(m_impl->top, &ctx, &r);
  // Embree marks an occluded ray by setting tfar to -inf.
  return r.tfar < 0.f;
}

void EmbreeScene::intersect(std::span<const Ray> rays, std::span<std::optional<Hit>> hits,
                            bool coherent) const {
  NR_CHECK(hits.size(), ==, rays.size());
  const Impl& im = *m_impl;
  // Auto: packets for incoherent rays only (see BatchApi for the measurements).
  const bool packets = im.options.batch_api == BatchApi::Packet ||
                       (im.options.batch_api == BatchApi::Auto && !coherent);
  std::atomic<int64_t> n_invalid{0};
  parallel_for(
      static_cast<int64_t>(rays.size()), kBatchGrain, [&](int64_t begin, int64_t end, int) {
        RTCIntersectContext ctx = make_context(coherent);
        int64_t invalid = 0;
        if (!packets) {
          // Gather the traceable rays, trace them as one stream, scatter the hits.
          StreamScratch& s = t_stream;
          s.ray_hits.resize(static_cast<size_t>(end - begin));
          s.index.resize(s.ray_hits.size());
          unsigned m = 0;
          for (int64_t i = begin; i < end; ++i) {
            hits[static_cast<size_t>(i)].reset();
            if (!ray_is_traceable(rays[static_cast<size_t>(i)])) {
              ++invalid;
              continue;
            }
            init_ray_hit(rays[static_cast<size_t>(i)], s.ray_hits[m]);
            s.index[m++] = static_cast<uint32_t>(i);
          }
          if (m > 0) rtcIntersect1M(im.top, &ctx, s.ray_hits.data(), m, sizeof(RTCRayHit));
          for (unsigned k = 0; k < m; ++k) {
            const RTCRayHit& rh = s.ray_hits[k];
            if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID) continue;
            hits[s.index[k]] =
                im.make_hit(rh.ray.tfar, rh.hit.geomID, rh.hit.instID[0], rh.hit.primID, rh.hit.u,
                            rh.hit.v, Vec3f(rh.hit.Ng_x, rh.hit.Ng_y, rh.hit.Ng_z));
          }
        } else {
          // Packets of 16 with a validity mask; untraceable rays stay masked off.
          for (int64_t g = begin; g < end; g += 16) {
            const int n = static_cast<int>(std::min<int64_t>(16, end - g));
            alignas(64) int valid[16];
            alignas(64) RTCRayHit16 p;
            for (int j = 0; j < 16; ++j) {
              // Every lane's fields are set; a lane without a traceable ray holds a harmless
              // one and stays masked off.
              const Ray* r = j < n ? &rays[static_cast<size_t>(g + j)] : nullptr;
              if (r) hits[static_cast<size_t>(g + j)].reset();
              const bool ok = r && ray_is_traceable(*r);
              if (r && !ok) ++invalid;
              valid[j] = ok ? -1 : 0;
              p.ray.org_x[j] = ok ? r->o.x : 0.f;
              p.ray.org_y[j] = ok ? r->o.y : 0.f;
              p.ray.org_z[j] = ok ? r->o.z : 0.f;
              p.ray.dir_x[j] = ok ? r->d.x : 0.f;
              p.ray.dir_y[j] = ok ? r->d.y : 0.f;
              p.ray.dir_z[j] = ok ? r->d.z : 1.f;
              p.ray.tnear[j] = ok ? r->tmin : 0.f;
              p.ray.tfar[j] = ok ? r->tmax : -1.f;
              p.ray.time[j] = 0.f;
              p.ray.mask[j] = ~0u;
              p.ray.id[j] = 0;
              p.ray.flags[j] = 0;
              p.hit.geomID[j] = RTC_INVALID_GEOMETRY_ID;
              p.hit.instID[0][j] = RTC_INVALID_GEOMETRY_ID;
            }
            rtcIntersect16(valid, im.top, &ctx, &p);
            for (int j = 0; j < n; ++j) {
              if (!valid[j] || p.hit.geomID[j] == RTC_INVALID_GEOMETRY_ID) continue;
              hits[static_cast<size_t>(g + j)] = im.make_hit(
                  p.ray.tfar[j], p.hit.geomID[j], p.hit.instID[0][j], p.hit.primID[j], p.hit.u[j],
                  p.hit.v[j], Vec3f(p.hit.Ng_x[j], p.hit.Ng_y[j], p.hit.Ng_z[j]));
            }
          }
        }
        if (invalid) n_invalid.fetch_add(invalid, std::memory_order_relaxed);
      });
  counters().rays.add(static_cast<int64_t>(rays.size()) - n_invalid.load());
  if (n_invalid.load()) counters().invalid_rays.add(n_invalid.load());
}

void EmbreeScene::occluded(std::span<const Ray> rays, std::span<uint8_t> occluded,
                           bool coherent) const {
  NR_CHECK(occluded.size(), ==, rays.size());
  const Impl& im = *m_impl;
  std::atomic<int64_t> n_invalid{0};
  // Embree 3.13.5 bug: on a scene with instances, a coherent rtcOccluded16 after any
  // incoherent one never returns (reproduced with plain Embree calls). A coherent
  // rtcOccluded1M hung too (EmbreeScene.SingleAndBatchedAgree, every run, once this file was
  // built with -fno-math-errno; why that build reaches it is not known). The flag is only a
  // hint, so occlusion queries drop it on scenes with instances, whichever API they use.
  const bool packets = im.options.batch_api == BatchApi::Packet;  // Auto: the stream API
  const bool flag_coherent = coherent && im.n_instanced == 0;
  parallel_for(static_cast<int64_t>(rays.size()), kBatchGrain,
               [&](int64_t begin, int64_t end, int) {
                 RTCIntersectContext ctx = make_context(flag_coherent);
                 int64_t invalid = 0;
                 if (!packets) {
                   StreamScratch& s = t_stream;
                   s.rays.resize(static_cast<size_t>(end - begin));
                   s.index.resize(s.rays.size());
                   unsigned m = 0;
                   for (int64_t i = begin; i < end; ++i) {
                     occluded[static_cast<size_t>(i)] = 0;
                     if (!ray_is_traceable(rays[static_cast<size_t>(i)])) {
                       ++invalid;
                       continue;
                     }
                     to_embree_ray(rays[static_cast<size_t>(i)], s.rays[m]);
                     s.index[m++] = static_cast<uint32_t>(i);
                   }
                   if (m > 0) rtcOccluded1M(im.top, &ctx, s.rays.data(), m, sizeof(RTCRay));
                   for (unsigned k = 0; k < m; ++k)
                     occluded[s.index[k]] = s.rays[k].tfar < 0.f ? 1 : 0;
                 } else {
                   for (int64_t g = begin; g < end; g += 16) {
                     const int n = static_cast<int>(std::min<int64_t>(16, end - g));
                     alignas(64) int valid[16];
                     alignas(64) RTCRay16 p;
                     for (int j = 0; j < 16; ++j) {
                       valid[j] = 0;
                       p.org_x[j] = p.org_y[j] = p.org_z[j] = 0.f;
                       p.dir_x[j] = p.dir_y[j] = 0.f;
                       p.dir_z[j] = 1.f;
                       p.tnear[j] = 0.f;
                       p.tfar[j] = -1.f;
                       p.time[j] = 0.f;
                       p.mask[j] = ~0u;
                       p.id[j] = 0;
                       p.flags[j] = 0;
                       if (j >= n) continue;
                       const Ray& r = rays[static_cast<size_t>(g + j)];
                       occluded[static_cast<size_t>(g + j)] = 0;
                       if (!ray_is_traceable(r)) {
                         ++invalid;
                         continue;
                       }
                       valid[j] = -1;
                       p.org_x[j] = r.o.x;
                       p.org_y[j] = r.o.y;
                       p.org_z[j] = r.o.z;
                       p.dir_x[j] = r.d.x;
                       p.dir_y[j] = r.d.y;
                       p.dir_z[j] = r.d.z;
                       p.tnear[j] = r.tmin;
                       p.tfar[j] = r.tmax;
                     }
                     rtcOccluded16(valid, im.top, &ctx, &p);
                     for (int j = 0; j < n; ++j)
                       if (valid[j] && p.tfar[j] < 0.f) occluded[static_cast<size_t>(g + j)] = 1;
                   }
                 }
                 if (invalid) n_invalid.fetch_add(invalid, std::memory_order_relaxed);
               });
  counters().shadow_rays.add(static_cast<int64_t>(rays.size()) - n_invalid.load());
  if (n_invalid.load()) counters().invalid_rays.add(n_invalid.load());
}

}  // namespace nrlab
