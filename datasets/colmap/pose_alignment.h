// Estimated cameras (COLMAP's) against true ones (the renderer's): a similarity transform
// (Umeyama, with scale) maps the estimate's camera centres onto the reference's; the errors
// are what is left. Also moves reference cameras into the estimate's frame, so that a method
// trained on estimated poses is evaluated on the true test views.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>

#include "datasets/formats/blender_dataset.h"

namespace nrlab::datasets {

/// p_reference = scale * rotation * p_estimate + translation.
struct Similarity {
  double scale = 1;
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();

  Eigen::Vector3d apply(const Eigen::Vector3d& p) const { return scale * (rotation * p) + translation; }
  /// world_from_camera mapped by the similarity: rotation composed, centre moved (the camera
  /// stays rigid: the scale applies to its position only).
  Transform apply(const Transform& world_from_camera) const;
  Similarity inverse() const;
};

struct PoseComparison {
  int matched = 0;                     ///< frames in both, by image file name
  std::vector<std::string> unmatched;  ///< reference frames without an estimate
  Similarity reference_from_estimate;
  double camera_radius = 0;    ///< the reference cameras' median distance from their focus
  double position_rms = 0;     ///< camera centres after alignment, reference units
  double position_rms_fraction = 0;  ///< position_rms / camera_radius
  double rotation_error_mean_deg = 0, rotation_error_max_deg = 0;
  double focal_error_mean_percent = 0;  ///< |fx_est - fx_ref| / fx_ref, mean over frames
};

/// Matches `estimate` and `reference` frames by image file name (the last path component),
/// fits the similarity on the matched camera centres and measures what remains. InputError
/// when fewer than 3 frames match (a similarity needs 3 points).
PoseComparison compare_poses(const std::vector<DatasetFrame>& estimate,
                             const std::vector<DatasetFrame>& reference);

}  // namespace nrlab::datasets
