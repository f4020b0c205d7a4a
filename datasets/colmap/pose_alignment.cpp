#include "datasets/colmap/pose_alignment.h"

#include <algorithm>
#include <cmath>
#include <map>

#include <Eigen/Geometry>

#include "core/base/error.h"
#include "core/base/format.h"
#include "datasets/formats/colmap_model.h"

namespace nrlab::datasets {

namespace {

double median(std::vector<double> v) {
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2), v.end());
  return v[v.size() / 2];
}

}  // namespace

Transform Similarity::apply(const Transform& world_from_camera) const {
  return rigid_pose(rotation * pose_rotation(world_from_camera), apply(pose_centre(world_from_camera)));
}

Similarity Similarity::inverse() const {
  Similarity s;
  s.scale = 1 / scale;
  s.rotation = rotation.transpose();
  s.translation = -(s.scale * (s.rotation * translation));
  return s;
}

PoseComparison compare_poses(const std::vector<DatasetFrame>& estimate,
                             const std::vector<DatasetFrame>& reference) {
  std::map<std::string, const DatasetFrame*> by_name;
  for (const auto& f : estimate) by_name[f.image_path.filename().string()] = &f;
  PoseComparison c;
  std::vector<std::pair<const DatasetFrame*, const DatasetFrame*>> pairs;  // (estimate, reference)
  for (const auto& f : reference) {
    auto it = by_name.find(f.image_path.filename().string());
    if (it == by_name.end()) c.unmatched.push_back(f.image_path.filename().string());
    else pairs.emplace_back(it->second, &f);
  }
  c.matched = static_cast<int>(pairs.size());
  if (pairs.size() < 3)
    throw InputError("reference", format("{} frames match the reference by file name; aligning "
                                         "needs at least 3",
                                         pairs.size()));
  Eigen::Matrix3Xd src(3, pairs.size()), dst(3, pairs.size());
  for (size_t i = 0; i < pairs.size(); ++i) {
    src.col(static_cast<Eigen::Index>(i)) = pose_centre(pairs[i].first->world_from_camera);
    dst.col(static_cast<Eigen::Index>(i)) = pose_centre(pairs[i].second->world_from_camera);
  }
  const Eigen::Matrix4d t = Eigen::umeyama(src, dst, true);
  Similarity& s = c.reference_from_estimate;
  s.scale = t.block<3, 1>(0, 0).norm();
  s.rotation = t.block<3, 3>(0, 0) / s.scale;
  s.translation = t.block<3, 1>(0, 3);
  // The reference rig's radius: distance from the point its optical axes meet (or their mean).
  std::vector<Eigen::Vector3d> origins, directions;
  for (const auto& [e, r] : pairs) {
    origins.push_back(pose_centre(r->world_from_camera));
    directions.push_back(-pose_rotation(r->world_from_camera).col(2));  // OpenGL: looking down -z
  }
  double spread = 0;
  Eigen::Vector3d focus = optical_axes_focus(origins, directions, &spread);
  if (!(spread > 0.1)) {
    focus = Eigen::Vector3d::Zero();
    for (const auto& o : origins) focus += o / static_cast<double>(origins.size());
  }
  std::vector<double> radius;
  double sq = 0, rot_sum = 0, focal_sum = 0;
  for (const auto& [e, r] : pairs) {
    const Eigen::Vector3d ref_c = pose_centre(r->world_from_camera);
    radius.push_back((ref_c - focus).norm());
    sq += (s.apply(pose_centre(e->world_from_camera)) - ref_c).squaredNorm();
    const Eigen::Matrix3d d = pose_rotation(r->world_from_camera).transpose() * s.rotation *
                              pose_rotation(e->world_from_camera);
    // The angle from the quaternion (2 atan2(|v|, |w|)): acos((trace - 1) / 2) loses half the
    // digits near 0, a floor of 0.02 degrees for matrices stored in float.
    const Eigen::Quaterniond q(d);
    const double angle = 2 * std::atan2(q.vec().norm(), std::abs(q.w())) * 180 / M_PI;
    rot_sum += angle;
    c.rotation_error_max_deg = std::max(c.rotation_error_max_deg, angle);
    focal_sum += std::abs(e->intrinsics.fx - r->intrinsics.fx) / r->intrinsics.fx;
  }
  const double n = static_cast<double>(pairs.size());
  c.camera_radius = median(radius);
  c.position_rms = std::sqrt(sq / n);
  c.position_rms_fraction = c.camera_radius > 0 ? c.position_rms / c.camera_radius : 0;
  c.rotation_error_mean_deg = rot_sum / n;
  c.focal_error_mean_percent = 100 * focal_sum / n;
  return c;
}

}  // namespace nrlab::datasets
