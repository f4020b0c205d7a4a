// EmbreeScene distance and inside/outside queries: closest points (rtcPointQuery), winding
// numbers, ray crossings and the multi-ray parity vote.
#include <algorithm>
#include <cmath>

#include "core/accel/embree_scene_impl.h"
#include "core/accel/triangle_geometry.h"
#include "core/accel/winding_number.h"
#include "core/base/check.h"

namespace nrlab {

namespace {

/// State of one closest-point query, passed to the callback as its user pointer.
struct PointQueryState {
  const EmbreeScene::Impl* impl = nullptr;
  Vec3d p;
  double best_d2 = 0;
  bool found = false;
  ClosestPoint result;
};

/// Called by rtcPointQuery for every triangle whose leaf overlaps the query sphere (or, under
/// non-similarity instance transforms, the box around the sphere in instance space).
bool closest_point_callback(RTCPointQueryFunctionArguments* args) {
  auto* state = static_cast<PointQueryState*>(args->userPtr);
  const EmbreeScene::Impl& im = *state->impl;
  const RTCPointQueryContext* ctx = args->context;
  const uint32_t instance = im.instance_of(
      args->geomID, ctx->instStackSize > 0 ? ctx->instID[0] : RTC_INVALID_GEOMETRY_ID);
  const uint32_t triangle = im.triangle_of(im.instances[instance], args->primID);
  // Always in world space: correct for every affine transform, not only similarities.
  Vec3f v[3];
  im.world_triangle(instance, triangle, v);
  const TrianglePoint q =
      closest_point_on_triangle(state->p, to_double(v[0]), to_double(v[1]), to_double(v[2]));
  const double d2 = length_squared(q.point - state->p);
  if (state->found && d2 >= state->best_d2) return false;
  state->found = true;
  state->best_d2 = d2;
  state->result.instance = instance;
  state->result.triangle = triangle;
  state->result.point = Vec3f(q.point);
  state->result.barycentrics = Vec2f(static_cast<float>(q.u), static_cast<float>(q.v));
  state->result.distance = static_cast<float>(std::sqrt(d2));
  // Shrink the query to the best distance, rounded up so that ties are still visited.
  const float r = next_float_up(state->result.distance);
  if (r < args->query->radius) {
    args->query->radius = r;
    return true;
  }
  return false;
}

/// n well-spread unit directions: a Fibonacci spiral, rotated by an irrational-looking angle
/// so that no direction is axis-aligned or along a lattice diagonal (grid-aligned meshes would
/// otherwise make every ray pass exactly through vertices).
std::vector<Vec3f> vote_directions(int n) {
  std::vector<Vec3f> dirs;
  const double golden = 3.14159265358979323846 * (3.0 - std::sqrt(5.0));
  for (int i = 0; i < n; ++i) {
    const double z = 1.0 - (2.0 * i + 1.0) / n;
    const double r = std::sqrt(std::max(0.0, 1.0 - z * z));
    const double phi = golden * i + 0.5772156649;
    // Tilt the spiral's axis off z by a fixed rotation about (1, 2, 3) / sqrt(14).
    Vec3d d(r * std::cos(phi), r * std::sin(phi), z);
    const Vec3d k = Vec3d(1, 2, 3) / std::sqrt(14.0);
    const double a = 0.7390851332, ca = std::cos(a), sa = std::sin(a);
    d = d * ca + cross(k, d) * sa + k * (dot(k, d) * (1 - ca));
    dirs.push_back(Vec3f(d));
  }
  return dirs;
}

}  // namespace

std::optional<ClosestPoint> EmbreeScene::closest_point(const Vec3f& p, float max_distance) const {
  count_single_point_query();
  if (!is_finite(p) || !(max_distance >= 0.f) || m_impl->n_triangles == 0) return std::nullopt;
  PointQueryState state;
  state.impl = m_impl.get();
  state.p = to_double(p);
  RTCPointQuery query;
  query.x = p.x;
  query.y = p.y;
  query.z = p.z;
  query.time = 0.f;
  query.radius = max_distance;
  RTCPointQueryContext ctx;
  rtcInitPointQueryContext(&ctx);
  rtcPointQuery(m_impl->top, &query, &ctx, &closest_point_callback, &state);
  if (!state.found || state.result.distance > max_distance) return std::nullopt;
  return state.result;
}

double EmbreeScene::winding_number(size_t instance, const Vec3f& p) const {
  const Impl& im = *m_impl;
  NR_CHECK(instance, <, im.instances.size());
  const InstanceRecord& inst = im.instances[instance];
  return nrlab::winding_number(im.meshes[inst.mesh], inst.world_from_object, p);
}

double EmbreeScene::winding_number(const Vec3f& p) const {
  double w = 0;
  for (size_t i = 0; i < m_impl->instances.size(); ++i) w += winding_number(i, p);
  return w;
}

RayCrossings EmbreeScene::count_crossings(const Vec3f& p, const Vec3f& d) const {
  const Impl& im = *m_impl;
  RayCrossings out;
  Ray ray{p, d, 0.f, kInfinity};
  if (!ray_is_traceable(ray)) {
    out.ambiguous = true;
    return out;
  }
  // A hit this close to an edge (in barycentric units) may be shared with the neighbour, or
  // may have been reported on the wrong side of a silhouette: the parity is in doubt. At
  // 1e-5 a random ray is discarded with probability ~1e-4 per crossing.
  constexpr float kEdgeBarycentric = 1e-5f;
  // Two hits within this relative t are one point of the surface (coincident triangles).
  constexpr float kSameT = 1e-6f;
  float prev_t = -kInfinity;
  RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  // Repeated traversal: each pass starts just beyond the previous hit. Every primitive is
  // found once (its t is deterministic, so spatial-split duplicates are skipped too).
  for (int pass = 0; pass < 100000; ++pass) {
    RTCRayHit rh;
    to_embree_ray(ray, rh.ray);
    rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
    rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
    rtcIntersect1(im.top, &ctx, &rh);
    if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID) break;
    const float t = rh.ray.tfar;
    const float b0 = 1.f - rh.hit.u - rh.hit.v;
    if (std::min({b0, rh.hit.u, rh.hit.v}) < kEdgeBarycentric) out.ambiguous = true;
    if (t - prev_t <= kSameT * std::abs(t)) out.ambiguous = true;
    ++out.crossings;
    prev_t = t;
    ray.tmin = next_float_up(t);
    if (!(ray.tmin <= ray.tmax) || std::isinf(ray.tmin)) break;
  }
  count_single_rays(out.crossings + 1);
  return out;
}

InsideVote EmbreeScene::inside_by_parity(const Vec3f& p, int n_rays) const {
  NR_CHECK(n_rays, >=, 1);
  // The directions depend only on n: computed once per count and thread.
  thread_local std::vector<Vec3f> dirs;
  if (dirs.size() != static_cast<size_t>(n_rays)) dirs = vote_directions(n_rays);
  return inside_by_parity(p, std::span<const Vec3f>(dirs));
}

InsideVote EmbreeScene::inside_by_parity(const Vec3f& p, std::span<const Vec3f> directions) const {
  InsideVote vote;
  for (const Vec3f& d : directions) {
    const RayCrossings c = count_crossings(p, d);
    if (c.ambiguous)
      ++vote.ambiguous_rays;
    else if (c.crossings % 2 == 1)
      ++vote.inside_votes;
    else
      ++vote.outside_votes;
  }
  // A strict majority of the unambiguous rays decides; a tie (or no clean ray at all) goes to
  // the exact winding number.
  if (vote.inside_votes != vote.outside_votes) {
    vote.inside = vote.inside_votes > vote.outside_votes;
  } else {
    vote.used_winding_number = true;
    vote.inside = winding_number(p) > 0.5;
  }
  return vote;
}

bool EmbreeScene::inside(const Vec3f& p, InsideMethod method) const {
  return method == InsideMethod::WindingNumber ? winding_number(p) > 0.5
                                               : inside_by_parity(p).inside;
}

}  // namespace nrlab
