// COLMAP sparse models (cameras, images, points3D) in COLMAP's text and binary formats, as
// COLMAP 3.x writes them (src/base/reconstruction.cc): the reader, the camera models nrlab
// supports, and the conversion between COLMAP's poses and the framework's cameras.
//
// Conventions, COLMAP's: an image stores camera_from_world (x_cam = R x_world + t, R from the
// unit quaternion qvec = (w, x, y, z)); camera axes are OpenCV's (x right, y down, looking down
// +z); pixel coordinates start at the image's top-left corner, the first pixel's centre at
// (0.5, 0.5), as the framework's. The framework's cameras (DatasetFrame) are world_from_camera
// in the OpenGL convention (x right, y up, looking down -z): the two differ by diag(1, -1, -1).
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "core/math/transform.h"
#include "datasets/formats/blender_dataset.h"

namespace nrlab::datasets {

/// The camera models nrlab reads, with COLMAP's ids. Parameters in COLMAP's order:
/// SIMPLE_PINHOLE f, cx, cy; PINHOLE fx, fy, cx, cy; SIMPLE_RADIAL f, cx, cy, k;
/// RADIAL f, cx, cy, k1, k2; OPENCV fx, fy, cx, cy, k1, k2, p1, p2.
enum class ColmapCameraModel : int {
  SimplePinhole = 0,
  Pinhole = 1,
  SimpleRadial = 2,
  Radial = 3,
  OpenCv = 4,
};

/// COLMAP's name of a model id ("OPENCV_FISHEYE" for 5, ...; "unknown" past the list).
std::string colmap_model_name(int model_id);

struct ColmapCamera {
  uint32_t id = 0;
  ColmapCameraModel model = ColmapCameraModel::Pinhole;
  int width = 0, height = 0;
  std::vector<double> params;

  double fx() const { return params[0]; }
  double fy() const;
  double cx() const;
  double cy() const;
  /// OpenCV's distortion coefficients (k1, k2, p1, p2) of this model (zeros for pinholes).
  std::array<double, 4> distortion() const;
  bool has_distortion() const;

  /// The pixel of a point in camera coordinates (OpenCV axes), distortion applied as COLMAP's
  /// camera_models.h does. Points at or behind z = 0 give NaN.
  Eigen::Vector2d project(const Eigen::Vector3d& p_camera) const;
  /// The inverse: undistorted normalized coordinates (x / z, y / z) of a pixel
  /// (cv::undistortPoints).
  Eigen::Vector2d unproject(const Eigen::Vector2d& pixel) const;
  /// Pinhole intrinsics (InputError naming the camera when it has distortion: undistort the
  /// images first, `colmap image_undistorter` or `nrlab colmap`).
  Intrinsics pinhole() const;
};

struct ColmapImage {
  uint32_t id = 0;
  Eigen::Quaterniond camera_from_world_rotation = Eigen::Quaterniond::Identity();
  Eigen::Vector3d camera_from_world_translation = Eigen::Vector3d::Zero();
  uint32_t camera_id = 0;
  std::string name;                 ///< the image file, relative to the image folder
  std::vector<Eigen::Vector2d> xys; ///< keypoints in pixels
  std::vector<int64_t> point3d_ids; ///< per keypoint; -1 when it has no 3D point

  /// The camera centre in world space (-R^T t).
  Eigen::Vector3d centre() const;
  /// A world point in this image's camera coordinates (OpenCV axes).
  Eigen::Vector3d to_camera(const Eigen::Vector3d& p_world) const;
};

struct ColmapPoint {
  uint64_t id = 0;
  Eigen::Vector3d xyz = Eigen::Vector3d::Zero();
  std::array<uint8_t, 3> rgb{};
  double error = 0;  ///< COLMAP's mean reprojection error over the track, pixels
  struct TrackElement {
    uint32_t image_id = 0, point2d_index = 0;
  };
  std::vector<TrackElement> track;
};

struct ColmapModel {
  std::filesystem::path folder;
  bool binary = false;  ///< read from .bin files
  std::map<uint32_t, ColmapCamera> cameras;
  std::map<uint32_t, ColmapImage> images;
  std::map<uint64_t, ColmapPoint> points;

  /// "N cameras, N images, N points (text|binary)".
  std::string description() const;
};

/// Reads a model folder: cameras.bin, images.bin and points3D.bin when cameras.bin exists,
/// else the .txt files (COLMAP's own rule). points3D may be missing (an empty point set).
/// InputError naming the file and record for: a missing file, a truncated or corrupt binary
/// file, a malformed text line, an unsupported or unknown camera model (by name), a parameter
/// count that does not fit the model, NaN or Inf anywhere, a non-unit quaternion, an image
/// whose camera is not in the model, a track naming an image or keypoint that does not exist.
ColmapModel read_colmap_model(const std::filesystem::path& folder);

/// Writes a model in COLMAP's text format (cameras.txt, images.txt, points3D.txt; each file
/// written to a temporary name and renamed).
void write_colmap_model_text(const ColmapModel& model, const std::filesystem::path& folder);
/// Writes a model in COLMAP's binary format (cameras.bin, images.bin, points3D.bin).
void write_colmap_model_binary(const ColmapModel& model, const std::filesystem::path& folder);

/// The framework's world_from_camera (OpenGL axes) of a COLMAP image.
Transform world_from_camera_gl(const ColmapImage& image);
/// Its rotation in double precision: camera axes (OpenGL) in world space, as columns.
Eigen::Matrix3d gl_rotation(const ColmapImage& image);
/// A rigid world_from_camera from its rotation (camera axes as columns) and centre, and the two
/// back from a transform (float, as the framework stores cameras).
Transform rigid_pose(const Eigen::Matrix3d& rotation, const Eigen::Vector3d& centre);
Eigen::Matrix3d pose_rotation(const Transform& world_from_camera);
Eigen::Vector3d pose_centre(const Transform& world_from_camera);
/// The inverse: COLMAP's camera_from_world rotation and translation of a framework camera
/// (world_from_camera in OpenGL axes, rigid; InternalError otherwise).
void set_camera_from_world(const Transform& world_from_camera, ColmapImage& image);

/// Reprojection error of one track element: pixels between the keypoint and the projection of
/// its 3D point. The mean over a point's track is what COLMAP stores as its error.
double reprojection_error(const ColmapModel& model, const ColmapPoint& point,
                          const ColmapPoint::TrackElement& element);

/// The point nearest every camera's optical axis (origins o_i, unit directions d_i) in the
/// least-squares sense: sum (I - d d^T)(p - o) = 0. `spread` (if given) receives the smallest
/// eigenvalue of the mean of (I - d d^T): near 0 when the axes are close to parallel (a
/// forward-facing capture, no meeting point), up to 2/3 for axes from every direction.
Eigen::Vector3d optical_axes_focus(const std::vector<Eigen::Vector3d>& origins,
                                   const std::vector<Eigen::Vector3d>& directions,
                                   double* spread = nullptr);

/// Where a model's scene goes in the framework's box: p_box = scale * (p_world - centre).
struct SceneNormalization {
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  double scale = 1;
  /// How the centre was found: "camera axes" (the point nearest every camera's optical axis:
  /// cameras looking inwards at an object), "points" (the median of the 3D points, when the
  /// axes are close to parallel, as in a forward-facing capture) or "cameras" (their mean,
  /// for parallel axes and fewer than 16 points).
  std::string centre_from;
  double camera_radius = 0;  ///< median camera distance from the centre, after scaling
};

/// The model's images in name order (splits do not depend on COLMAP's ids), and whether image
/// `i` of `n` in that order is held out as a test view with every `every`th held out (0: none;
/// a single image always trains).
std::vector<const ColmapImage*> images_by_name(const ColmapModel& model);
inline bool held_out(size_t i, size_t n, size_t every) { return every > 0 && n > 1 && i % every == 0; }

/// An image's world_from_camera (OpenGL axes) in the frame `n` maps to: the rotation unchanged,
/// the centre moved and scaled. What `nrlab colmap` writes and a COLMAP folder loads as.
Transform normalized_world_from_camera(const ColmapImage& image, const SceneNormalization& n);

/// Centre and scale so that the scene's content fits the unit sphere: the centre from the
/// cameras' optical axes (or the points' median), the scale from the 90th percentile of the
/// points' distances to it (outlier points, far background, do not inflate the scene), or the
/// cameras' median distance when the model has fewer than 16 points.
SceneNormalization normalize_scene(const ColmapModel& model);

}  // namespace nrlab::datasets
