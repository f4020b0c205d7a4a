// COLMAP cameras and poses in the framework: projection with COLMAP's distortion models,
// undistortion with OpenCV's (the same polynomial: COLMAP's OPENCV model is OpenCV's with
// k3 = 0, RADIAL and SIMPLE_RADIAL are it with p1 = p2 = 0), the change of axes between
// COLMAP's camera_from_world and the framework's world_from_camera, reprojection errors and
// the normalization of a scene into the framework's box.
#include <algorithm>
#include <cmath>
#include <limits>

#include <Eigen/Eigenvalues>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>

#include "core/base/check.h"
#include "core/base/error.h"
#include "core/base/format.h"
#include "datasets/formats/colmap_model.h"

namespace nrlab::datasets {

namespace {

/// COLMAP's (and OpenCV's) camera axes against OpenGL's: y and z flip.
const Eigen::Matrix3d kFlipYz = Eigen::Vector3d(1, -1, -1).asDiagonal();

double percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0;
  const size_t k = std::min(v.size() - 1, static_cast<size_t>(q * static_cast<double>(v.size() - 1) + 0.5));
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(k), v.end());
  return v[k];
}

}  // namespace

double ColmapCamera::fy() const {
  return model == ColmapCameraModel::Pinhole || model == ColmapCameraModel::OpenCv ? params[1] : params[0];
}

double ColmapCamera::cx() const {
  return model == ColmapCameraModel::Pinhole || model == ColmapCameraModel::OpenCv ? params[2] : params[1];
}

double ColmapCamera::cy() const {
  return model == ColmapCameraModel::Pinhole || model == ColmapCameraModel::OpenCv ? params[3] : params[2];
}

std::array<double, 4> ColmapCamera::distortion() const {
  switch (model) {
    case ColmapCameraModel::SimpleRadial: return {params[3], 0, 0, 0};
    case ColmapCameraModel::Radial: return {params[3], params[4], 0, 0};
    case ColmapCameraModel::OpenCv: return {params[4], params[5], params[6], params[7]};
    default: return {0, 0, 0, 0};
  }
}

bool ColmapCamera::has_distortion() const {
  for (double d : distortion())
    if (d != 0) return true;
  return false;
}

Eigen::Vector2d ColmapCamera::project(const Eigen::Vector3d& p) const {
  if (!(p.z() > 0)) return {std::nan(""), std::nan("")};
  const double u = p.x() / p.z(), v = p.y() / p.z();
  const auto [k1, k2, p1, p2] = distortion();
  // COLMAP's camera_models.h, Distortion(): the same for every model here once the missing
  // coefficients are zero.
  const double uu = u * u, vv = v * v, uv = u * v, r2 = uu + vv;
  const double radial = k1 * r2 + k2 * r2 * r2;
  const double du = u * radial + 2 * p1 * uv + p2 * (r2 + 2 * uu);
  const double dv = v * radial + 2 * p2 * uv + p1 * (r2 + 2 * vv);
  return {fx() * (u + du) + cx(), fy() * (v + dv) + cy()};
}

Eigen::Vector2d ColmapCamera::unproject(const Eigen::Vector2d& pixel) const {
  const double k[9] = {fx(), 0, cx(), 0, fy(), cy(), 0, 0, 1};
  const auto d = distortion();
  const cv::Mat camera(3, 3, CV_64F, const_cast<double*>(k));
  const cv::Mat coeffs(1, 4, CV_64F, const_cast<double*>(d.data()));
  std::vector<cv::Point2d> in = {{pixel.x(), pixel.y()}}, out;
  // OpenCV's default of 5 iterations leaves 1e-3 px at the corners of a strongly distorted
  // image; 100 iterations or 1e-12 converge to rounding.
  cv::undistortPoints(in, out, camera, coeffs, cv::noArray(), cv::noArray(),
                      cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 100, 1e-12));
  return {out[0].x, out[0].y};
}

Intrinsics ColmapCamera::pinhole() const {
  if (has_distortion())
    throw InputError(format("camera {}", id),
                     format("{} with distortion coefficients: nrlab trains on pinhole images; undistort "
                            "them first (`nrlab colmap`, or `colmap image_undistorter`)",
                            colmap_model_name(static_cast<int>(model))));
  Intrinsics k;
  k.fx = fx();
  k.fy = fy();
  k.cx = cx();
  k.cy = cy();
  k.width = width;
  k.height = height;
  return k;
}

Eigen::Vector3d ColmapImage::centre() const {
  return -(camera_from_world_rotation.conjugate() * camera_from_world_translation);
}

Eigen::Vector3d ColmapImage::to_camera(const Eigen::Vector3d& p_world) const {
  return camera_from_world_rotation * p_world + camera_from_world_translation;
}

Eigen::Matrix3d gl_rotation(const ColmapImage& image) {
  // world_from_camera_cv = [R^T | -R^T t]; OpenGL axes: its columns y and z negated.
  return image.camera_from_world_rotation.toRotationMatrix().transpose() * kFlipYz;
}

Transform rigid_pose(const Eigen::Matrix3d& rotation, const Eigen::Vector3d& centre) {
  std::array<float, 16> v{};
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) v[size_t(i * 4 + j)] = static_cast<float>(rotation(i, j));
    v[size_t(i * 4 + 3)] = static_cast<float>(centre[i]);
  }
  v[15] = 1;
  return Transform(Matrix4::from_rows(v));
}

Eigen::Matrix3d pose_rotation(const Transform& world_from_camera) {
  Eigen::Matrix3d r;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) r(i, j) = world_from_camera.matrix().m[i][j];
  return r;
}

Eigen::Vector3d pose_centre(const Transform& world_from_camera) {
  const Matrix4& m = world_from_camera.matrix();
  return {m.m[0][3], m.m[1][3], m.m[2][3]};
}

std::vector<const ColmapImage*> images_by_name(const ColmapModel& model) {
  std::vector<const ColmapImage*> images;
  for (const auto& [id, im] : model.images) images.push_back(&im);
  std::sort(images.begin(), images.end(), [](auto* a, auto* b) { return a->name < b->name; });
  return images;
}

Transform world_from_camera_gl(const ColmapImage& image) {
  return rigid_pose(gl_rotation(image), image.centre());
}

Transform normalized_world_from_camera(const ColmapImage& image, const SceneNormalization& n) {
  return rigid_pose(gl_rotation(image), n.scale * (image.centre() - n.centre));
}

void set_camera_from_world(const Transform& world_from_camera, ColmapImage& image) {
  const Eigen::Matrix3d r = pose_rotation(world_from_camera);  // OpenGL axes
  const Eigen::Vector3d c = pose_centre(world_from_camera);
  NR_CHECK_MSG(std::abs(r.determinant() - 1) < 1e-4 && (r.transpose() * r - Eigen::Matrix3d::Identity()).norm() < 1e-4,
               "set_camera_from_world: the camera transform is not rigid");
  const Eigen::Matrix3d camera_from_world = (r * kFlipYz).transpose();
  image.camera_from_world_rotation = Eigen::Quaterniond(camera_from_world).normalized();
  image.camera_from_world_translation = -(camera_from_world * c);
}

double reprojection_error(const ColmapModel& model, const ColmapPoint& point,
                          const ColmapPoint::TrackElement& element) {
  const ColmapImage& im = model.images.at(element.image_id);
  const ColmapCamera& cam = model.cameras.at(im.camera_id);
  const Eigen::Vector2d projected = cam.project(im.to_camera(point.xyz));
  return (projected - im.xys.at(element.point2d_index)).norm();
}

Eigen::Vector3d optical_axes_focus(const std::vector<Eigen::Vector3d>& origins,
                                   const std::vector<Eigen::Vector3d>& directions, double* spread) {
  NR_CHECK(origins.size(), ==, directions.size());
  NR_CHECK_MSG(!origins.empty(), "optical_axes_focus: no cameras");
  Eigen::Matrix3d a = Eigen::Matrix3d::Zero();
  Eigen::Vector3d b = Eigen::Vector3d::Zero();
  for (size_t i = 0; i < origins.size(); ++i) {
    const Eigen::Vector3d d = directions[i].normalized();
    const Eigen::Matrix3d p = Eigen::Matrix3d::Identity() - d * d.transpose();
    a += p;
    b += p * origins[i];
  }
  if (spread)
    *spread = Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(a).eigenvalues()[0] / static_cast<double>(origins.size());
  return a.ldlt().solve(b);
}

SceneNormalization normalize_scene(const ColmapModel& model) {
  NR_CHECK_MSG(!model.images.empty(), "normalize_scene: the model has no images");
  SceneNormalization n;
  std::vector<Eigen::Vector3d> origins, directions;
  for (const auto& [id, im] : model.images) {
    origins.push_back(im.centre());
    directions.push_back(im.camera_from_world_rotation.conjugate() * Eigen::Vector3d::UnitZ());
  }
  double spread = 0;
  const Eigen::Vector3d focus = optical_axes_focus(origins, directions, &spread);
  // 0.1: optical axes spread over more than about +-20 degrees in every direction.
  if (spread > 0.1) {
    n.centre = focus;
    n.centre_from = "camera axes";
  } else if (model.points.size() >= 16) {
    std::vector<double> xs[3];
    for (const auto& [id, p] : model.points)
      for (int d = 0; d < 3; ++d) xs[d].push_back(p.xyz[d]);
    for (int d = 0; d < 3; ++d) n.centre[d] = percentile(xs[d], 0.5);
    n.centre_from = "points";
  } else {
    n.centre = Eigen::Vector3d::Zero();
    for (const auto& o : origins) n.centre += o / static_cast<double>(origins.size());
    n.centre_from = "cameras";
  }
  std::vector<double> camera_distance;
  for (const auto& [id, im] : model.images) camera_distance.push_back((im.centre() - n.centre).norm());
  double extent = 0;
  if (model.points.size() >= 16) {
    std::vector<double> point_distance;
    for (const auto& [id, p] : model.points) point_distance.push_back((p.xyz - n.centre).norm());
    extent = percentile(point_distance, 0.9);
  } else {
    extent = percentile(camera_distance, 0.5);
  }
  if (!(extent > 0) || !std::isfinite(extent))
    throw InputError(model.folder.string(), "the scene has no extent (every point and camera in one place)");
  n.scale = 1 / extent;
  n.camera_radius = percentile(camera_distance, 0.5) * n.scale;
  return n;
}

}  // namespace nrlab::datasets
