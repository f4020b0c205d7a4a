// Cameras: perspective (pinhole with general intrinsics) and orthographic, plus explicit
// conversions between the two camera conventions users bring:
//   OpenGL / Blender / nerfstudio / instant-ngp transforms.json: x right, y up, looking down -z.
//   OpenCV / COLMAP: x right, y down, looking down +z.
// nrlab's world_from_camera transforms are always in the OpenGL convention.
//
// Film coordinates are in pixels: (0, 0) is the top-left corner of the image, (W, H) the
// bottom-right, and pixel (i, j) covers [i, i+1) x [j, j+1) with its centre at (i+0.5, j+0.5),
// the same as OpenCV's principal-point convention with a +0.5 shift (documented in
// intrinsics()).
#pragma once

#include <optional>
#include <string>

#include "core/math/ray.h"
#include "core/math/transform.h"
#include "core/scene/scene.h"

namespace nrlab {

/// Pinhole intrinsics in pixels (OpenCV convention: a point (x, y, z) in OpenCV camera space
/// projects to (fx x/z + cx, fy y/z + cy), where the centre of the top-left pixel is (0.5, 0.5)).
struct Intrinsics {
  float fx = 0, fy = 0, cx = 0, cy = 0;
  int width = 0, height = 0;

  /// Square pixels, principal point at the image centre, vertical field of view in degrees.
  static Intrinsics from_fov_y(float fov_y_deg, int width, int height);
  float fov_x_deg() const;
  float fov_y_deg() const;
  std::string to_string() const;
};

/// gl_from_cv: flips y and z. The same matrix maps GL camera space to CV camera space.
Transform gl_from_cv();
/// world_from_camera (GL convention) from a world_from_camera in the OpenCV convention.
Transform world_from_gl_camera(const Transform& world_from_cv_camera);
/// world_from_camera (OpenCV convention) from one in the GL convention.
Transform world_from_cv_camera(const Transform& world_from_gl_camera);
/// COLMAP stores camera_from_world as a unit quaternion (qw, qx, qy, qz) and a translation t,
/// in OpenCV axes. Returns world_from_camera in the GL convention.
Transform world_from_camera_from_colmap(const Vec4f& q_wxyz, const Vec3f& t);
/// The inverse of world_from_camera_from_colmap: COLMAP's (q_wxyz, t) for a GL world_from_camera
/// (the rotation part must be a rotation).
void colmap_from_world_from_camera(const Transform& world_from_camera, Vec4f* q_wxyz, Vec3f* t);

class Camera {
 public:
  enum class Projection { Perspective, Orthographic };

  /// A perspective camera from intrinsics and a GL-convention pose.
  Camera(const Intrinsics& intrinsics, const Transform& world_from_camera);
  /// A camera from a scene's description for a film of `resolution` pixels. The film's aspect
  /// ratio wins over a differing `desc.aspect` (the vertical field of view is kept).
  Camera(const CameraDesc& desc, Vec2i resolution);

  /// The ray through film position `p_film` (pixels, see the file comment). Directions are
  /// normalized; tmin is the near plane distance along the ray.
  Ray generate_ray(const Vec2f& p_film) const;
  /// Film position of a world-space point; nullopt when it is behind the camera.
  std::optional<Vec2f> project(const Vec3f& p_world) const;

  Projection projection() const { return m_projection; }
  const Intrinsics& intrinsics() const { return m_intrinsics; }
  const Transform& world_from_camera() const { return m_world_from_camera; }
  Vec3f position() const { return m_world_from_camera.point(Vec3f(0.f)); }
  Vec2i resolution() const { return {m_intrinsics.width, m_intrinsics.height}; }
  std::string to_string() const;

 private:
  Projection m_projection = Projection::Perspective;
  Intrinsics m_intrinsics;
  Transform m_world_from_camera;
  float m_ortho_height = 2.f;  ///< world units spanned by the image height (orthographic)
  float m_znear = 0.f;
};

}  // namespace nrlab
