#include "core/camera/camera.h"

#include <cmath>

#include "core/base/error.h"
#include "core/base/format.h"
#include "core/base/log.h"

namespace nrlab {

Intrinsics Intrinsics::from_fov_y(float fov_y_deg, int width, int height) {
  if (!(fov_y_deg > 0.f && fov_y_deg < 180.f))
    throw InputError(SourceLocation{},
                     format("field of view {} degrees is outside (0, 180)", fov_y_deg));
  if (width <= 0 || height <= 0)
    throw InputError(SourceLocation{},
                     format("film resolution {}x{} is not positive", width, height));
  Intrinsics k;
  k.width = width;
  k.height = height;
  k.fy = 0.5f * static_cast<float>(height) / std::tan(0.5f * radians(fov_y_deg));
  k.fx = k.fy;
  k.cx = 0.5f * static_cast<float>(width);
  k.cy = 0.5f * static_cast<float>(height);
  return k;
}

float Intrinsics::fov_x_deg() const {
  return degrees(2.f * std::atan(0.5f * static_cast<float>(width) / fx));
}
float Intrinsics::fov_y_deg() const {
  return degrees(2.f * std::atan(0.5f * static_cast<float>(height) / fy));
}

std::string Intrinsics::to_string() const {
  return format("Intrinsics(fx {}, fy {}, cx {}, cy {}, {}x{})", fx, fy, cx, cy, width, height);
}

Transform gl_from_cv() {
  Matrix4 m = Matrix4::identity();
  m.m[1][1] = -1.f;
  m.m[2][2] = -1.f;
  return Transform(m, m);
}

Transform world_from_gl_camera(const Transform& world_from_cv_camera) {
  // p_world = world_from_cv * cv_from_gl * p_gl, and cv_from_gl == gl_from_cv.
  return world_from_cv_camera * gl_from_cv();
}

Transform world_from_cv_camera(const Transform& world_from_gl_camera) {
  return world_from_gl_camera * gl_from_cv();
}

Transform world_from_camera_from_colmap(const Vec4f& q_wxyz, const Vec3f& t) {
  // COLMAP: X_cam = R X_world + t, with R from the quaternion (w, x, y, z), in OpenCV axes.
  Transform rotation = Transform::from_quaternion({q_wxyz.y, q_wxyz.z, q_wxyz.w, q_wxyz.x});
  Transform cv_from_world = Transform::translate(t) * rotation;
  return world_from_gl_camera(cv_from_world.inverse());
}

void colmap_from_world_from_camera(const Transform& world_from_camera, Vec4f* q_wxyz, Vec3f* t) {
  Transform cv_from_world = world_from_cv_camera(world_from_camera).inverse();
  Matrix3 r = cv_from_world.matrix().linear();
  *t = cv_from_world.matrix().translation();
  // Rotation matrix to quaternion (Shepperd's method: pick the largest diagonal term for
  // stability).
  float trace = r.m[0][0] + r.m[1][1] + r.m[2][2];
  float w, x, y, z;
  if (trace > 0) {
    float s = std::sqrt(trace + 1.f) * 2.f;
    w = 0.25f * s;
    x = (r.m[2][1] - r.m[1][2]) / s;
    y = (r.m[0][2] - r.m[2][0]) / s;
    z = (r.m[1][0] - r.m[0][1]) / s;
  } else if (r.m[0][0] > r.m[1][1] && r.m[0][0] > r.m[2][2]) {
    float s = std::sqrt(1.f + r.m[0][0] - r.m[1][1] - r.m[2][2]) * 2.f;
    w = (r.m[2][1] - r.m[1][2]) / s;
    x = 0.25f * s;
    y = (r.m[0][1] + r.m[1][0]) / s;
    z = (r.m[0][2] + r.m[2][0]) / s;
  } else if (r.m[1][1] > r.m[2][2]) {
    float s = std::sqrt(1.f + r.m[1][1] - r.m[0][0] - r.m[2][2]) * 2.f;
    w = (r.m[0][2] - r.m[2][0]) / s;
    x = (r.m[0][1] + r.m[1][0]) / s;
    y = 0.25f * s;
    z = (r.m[1][2] + r.m[2][1]) / s;
  } else {
    float s = std::sqrt(1.f + r.m[2][2] - r.m[0][0] - r.m[1][1]) * 2.f;
    w = (r.m[1][0] - r.m[0][1]) / s;
    x = (r.m[0][2] + r.m[2][0]) / s;
    y = (r.m[1][2] + r.m[2][1]) / s;
    z = 0.25f * s;
  }
  // COLMAP's convention keeps w >= 0 (q and -q are the same rotation).
  if (w < 0) {
    w = -w;
    x = -x;
    y = -y;
    z = -z;
  }
  *q_wxyz = {w, x, y, z};
}

Camera::Camera(const Intrinsics& intrinsics, const Transform& world_from_camera)
    : m_intrinsics(intrinsics), m_world_from_camera(world_from_camera) {
  if (!(intrinsics.fx > 0 && intrinsics.fy > 0) || intrinsics.width <= 0 || intrinsics.height <= 0)
    throw InputError(SourceLocation{}, format("invalid camera intrinsics {}", intrinsics));
}

Camera::Camera(const CameraDesc& desc, Vec2i resolution)
    : m_world_from_camera(desc.world_from_camera) {
  float film_aspect = static_cast<float>(resolution.x) / static_cast<float>(resolution.y);
  if (desc.aspect > 0 && std::fabs(desc.aspect - film_aspect) > 1e-3f * film_aspect)
    log_warn(
        "camera '{}' has aspect ratio {} but the film is {}x{}; keeping the vertical field of view",
        desc.name, desc.aspect, resolution.x, resolution.y);
  m_znear = desc.znear;
  if (desc.projection == CameraDesc::Projection::Perspective) {
    m_projection = Projection::Perspective;
    m_intrinsics = Intrinsics::from_fov_y(desc.fov_y_deg, resolution.x, resolution.y);
  } else {
    if (!(desc.ortho_height > 0))
      throw InputError(SourceLocation{},
                       format("orthographic camera height {} is not positive", desc.ortho_height));
    m_projection = Projection::Orthographic;
    m_ortho_height = desc.ortho_height;
    m_intrinsics.width = resolution.x;
    m_intrinsics.height = resolution.y;
    // Pixels per world unit, so that intrinsics() still describes the pixel grid.
    m_intrinsics.fx = m_intrinsics.fy = static_cast<float>(resolution.y) / desc.ortho_height;
    m_intrinsics.cx = 0.5f * static_cast<float>(resolution.x);
    m_intrinsics.cy = 0.5f * static_cast<float>(resolution.y);
  }
}

Ray Camera::generate_ray(const Vec2f& p_film) const {
  const Intrinsics& k = m_intrinsics;
  // Film position to GL camera space: OpenCV's (x, y down, z forward) with y and z flipped.
  float x = (p_film.x - k.cx) / k.fx;
  float y = (p_film.y - k.cy) / k.fy;
  Ray ray;
  if (m_projection == Projection::Perspective) {
    // One normalization, in world space: the camera-space direction (x, -y, -1) has length
    // 1 / cos(angle to the axis), so the near plane at depth znear (along -z) lies at
    // distance znear |d| along the unit ray.
    const Vec3f d_camera(x, -y, -1.f);
    ray.o = m_world_from_camera.point(Vec3f(0.f));
    ray.d = normalize(m_world_from_camera.vector(d_camera));
    ray.tmin = m_znear * std::min(length(d_camera), 1e6f);
  } else {
    ray.o = m_world_from_camera.point(Vec3f(x, -y, 0.f));
    ray.d = normalize(m_world_from_camera.vector(Vec3f(0, 0, -1)));
    ray.tmin = m_znear;
  }
  return ray;
}

std::optional<Vec2f> Camera::project(const Vec3f& p_world) const {
  Vec3f p = m_world_from_camera.inverse().point(p_world);
  const Intrinsics& k = m_intrinsics;
  if (m_projection == Projection::Perspective) {
    if (p.z >= 0) return std::nullopt;  // behind the camera (GL looks down -z)
    float depth = -p.z;
    return Vec2f(k.fx * p.x / depth + k.cx, k.fy * -p.y / depth + k.cy);
  }
  return Vec2f(k.fx * p.x + k.cx, k.fy * -p.y + k.cy);
}

std::string Camera::to_string() const {
  return format("Camera({}, {}, position {})",
                m_projection == Projection::Perspective ? "perspective" : "orthographic",
                m_intrinsics, position());
}

}  // namespace nrlab
