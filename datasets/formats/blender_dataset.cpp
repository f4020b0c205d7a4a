#include "datasets/formats/blender_dataset.h"

#include <algorithm>
#include <cmath>
#include <tuple>

#include "core/base/error.h"
#include "core/base/format.h"
#include "core/base/fs.h"
#include "core/base/json.h"
#include "core/base/log.h"
#include "core/image/color.h"
#include "core/image/image_io.h"

namespace nrlab::datasets {

namespace fs = std::filesystem;

namespace {

std::optional<double> number(const Json& obj, const char* key, const std::string& where) {
  const Json* v = obj.find(key);
  if (!v || v->is_null()) return std::nullopt;
  if (!v->is_number() || !std::isfinite(v->as_number()))
    throw InputError(where, format("'{}' must be a finite number", key));
  return v->as_number();
}

/// Intrinsics given at one level (top or frame), over `base`.
Intrinsics read_intrinsics(const Json& obj, Intrinsics base, const std::string& where) {
  if (auto w = number(obj, "w", where)) base.width = static_cast<int>(*w);
  if (auto h = number(obj, "h", where)) base.height = static_cast<int>(*h);
  const auto angle_x = number(obj, "camera_angle_x", where);
  const auto angle_y = number(obj, "camera_angle_y", where);
  const auto fl_x = number(obj, "fl_x", where), fl_y = number(obj, "fl_y", where);
  for (auto [v, name] : {std::pair{angle_x, "camera_angle_x"}, {angle_y, "camera_angle_y"}})
    if (v && !(*v > 0 && *v < kPi)) throw InputError(where, format("'{}' must be in (0, pi) radians", name));
  for (auto [v, name] : {std::pair{fl_x, "fl_x"}, {fl_y, "fl_y"}})
    if (v && !(*v > 0)) throw InputError(where, format("'{}' must be positive", name));
  // Focal lengths from angles need the image size: keep the angles, resolve later.
  if (fl_x) base.fx = *fl_x;
  if (fl_y) base.fy = *fl_y;
  if (angle_x) base.fx = -*angle_x;  // negative: an angle, converted once the width is known
  if (angle_y) base.fy = -*angle_y;
  if (auto cx = number(obj, "cx", where)) base.cx = *cx;
  if (auto cy = number(obj, "cy", where)) base.cy = *cy;
  return base;
}

Transform read_pose(const Json& frame, const std::string& where) {
  const Json* m = frame.find("transform_matrix");
  if (!m) throw InputError(where, "the frame has no 'transform_matrix'");
  if (!m->is_array() || m->as_array().size() != 4)
    throw InputError(where, "'transform_matrix' must be a 4x4 list of rows");
  std::array<float, 16> v{};
  for (size_t r = 0; r < 4; ++r) {
    const Json& row = m->at(r);
    if (!row.is_array() || row.as_array().size() != 4)
      throw InputError(where, format("'transform_matrix' row {} must have 4 numbers", r));
    for (size_t c = 0; c < 4; ++c) {
      const Json& x = row.at(c);
      if (!x.is_number() || !std::isfinite(x.as_number()))
        throw InputError(where, format("'transform_matrix'[{}][{}] is not a finite number", r, c));
      v[r * 4 + c] = static_cast<float>(x.as_number());
    }
  }
  if (std::abs(v[12]) > 1e-5f || std::abs(v[13]) > 1e-5f || std::abs(v[14]) > 1e-5f ||
      std::abs(v[15] - 1) > 1e-5f)
    throw InputError(where, "'transform_matrix' must have the last row [0, 0, 0, 1]");
  // The camera axes must be orthogonal with one length (a rotation times a uniform scale).
  Vec3f ax(v[0], v[4], v[8]), ay(v[1], v[5], v[9]), az(v[2], v[6], v[10]);
  const float s = length(ax);
  if (!(s > 1e-8f) || std::abs(length(ay) - s) > 1e-3f * s || std::abs(length(az) - s) > 1e-3f * s ||
      std::abs(dot(ax, ay)) > 1e-3f * s * s || std::abs(dot(ax, az)) > 1e-3f * s * s ||
      std::abs(dot(ay, az)) > 1e-3f * s * s)
    throw InputError(where, "'transform_matrix' is not a rotation (with a uniform scale) and a "
                            "translation");
  return Transform(Matrix4::from_rows(v));
}

/// The image file of a frame: file_path as written, or with .png/.jpg/.exr added (the Blender
/// datasets leave the extension out).
fs::path find_image(const fs::path& dir, const std::string& file_path, const std::string& where) {
  const fs::path base = dir / file_path;
  if (fs::is_regular_file(base)) return base.lexically_normal();
  for (const char* ext : {".png", ".jpg", ".jpeg", ".exr"}) {
    fs::path p = base;
    p += ext;
    if (fs::is_regular_file(p)) return p.lexically_normal();
  }
  throw InputError(where, format("image '{}' not found (also tried .png, .jpg, .exr)", base.string()));
}

}  // namespace

Json transform_matrix_json(const Transform& world_from_camera) {
  const Matrix4& m = world_from_camera.matrix();
  Json rows = Json::array();
  for (int r = 0; r < 4; ++r) {
    Json row = Json::array();
    for (int c = 0; c < 4; ++c) row.push_back(static_cast<double>(m.m[r][c]));
    rows.push_back(row);
  }
  return rows;
}

Json frame_json(const std::string& file_path, const Transform& world_from_camera, const Intrinsics& k) {
  Json f = Json::object();
  f.set("file_path", file_path);
  f.set("transform_matrix", transform_matrix_json(world_from_camera));
  f.set("fl_x", k.fx);
  f.set("fl_y", k.fy);
  f.set("cx", k.cx);
  f.set("cy", k.cy);
  f.set("w", k.width);
  f.set("h", k.height);
  return f;
}

void load_frame_pixels(DatasetFrame& fr, const LoadOptions& options, int width, int height,
                       const std::string& where) {
  ReadOptions ro;
  ro.ldr_encoding = LdrEncoding::Raw;  // display values, as NeRF trains and evaluates on
  Image img = read_image(fr.image_path, ro);
  if (!img.all_finite()) throw InputError(fr.image_path.string(), "the image holds NaN or Inf values");
  if (image_format_for_path(fr.image_path) == ImageFormat::Exr) {
    // Linear EXR to display values, like the PNGs (alpha stays as it is).
    for (int y = 0; y < img.height(); ++y)
      for (int x = 0; x < img.width(); ++x)
        for (int c = 0; c < std::min(3, img.channels()); ++c) img.at(x, y, c) = linear_to_srgb(img.at(x, y, c));
  }
  if ((width && img.width() != width) || (height && img.height() != height))
    throw InputError(where, format("image '{}' is {}x{} but the cameras say {}x{}", fr.image_path.string(),
                                   img.width(), img.height(), width, height));
  const int w = img.width(), h = img.height();
  fr.rgb = Image(w, h, 3);
  const bool has_alpha = img.channels() == 4 || img.channels() == 2;
  if (has_alpha) fr.alpha = Image(w, h, 1);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const Rgb c = img.rgb(x, y);
      const float a = has_alpha ? std::clamp(img.at(x, y, img.channels() - 1), 0.f, 1.f) : 1.f;
      if (has_alpha) fr.alpha.at(x, y, 0) = a;
      for (int ch = 0; ch < 3; ++ch)
        fr.rgb.at(x, y, ch) = std::clamp(c[ch], 0.f, 1.f) * a + options.background[ch] * (1 - a);
    }
}

MultiViewSplit load_blender_split(const fs::path& root, const std::string& split,
                                  const LoadOptions& options) {
  MultiViewSplit out;
  out.split = split;
  out.background = options.background;
  if (fs::is_regular_file(root)) {
    out.transforms = root;
  } else {
    out.transforms = root / ("transforms_" + split + ".json");
    if (!fs::exists(out.transforms) && fs::exists(root / "transforms.json")) {
      out.transforms = root / "transforms.json";
      out.split = "all";
    }
  }
  if (!fs::exists(out.transforms))
    throw InputError(out.transforms.string(),
                     format("no transforms for split '{}' (nor transforms.json)", split));
  const Json j = Json::parse_file(out.transforms.string());
  const std::string file = out.transforms.string();
  if (!j.is_object()) throw InputError(file, "must be a JSON object");
  const Intrinsics top = read_intrinsics(j, {}, file);
  if (auto a = number(j, "aabb_scale", file)) {
    if (!(*a > 0)) throw InputError(file, "'aabb_scale' must be positive");
    out.aabb_scale = *a;
  }
  const Json* frames = j.find("frames");
  if (!frames || !frames->is_array() || frames->as_array().empty())
    throw InputError(file, "no frames (expected a non-empty 'frames' list)");
  const fs::path dir = out.transforms.parent_path();
  for (size_t i = 0; i < frames->as_array().size(); ++i) {
    const Json& f = frames->at(i);
    const std::string where = format("{}: frame {}", file, i);
    if (!f.is_object()) throw InputError(where, "must be an object");
    const Json* path = f.find("file_path");
    if (!path || !path->is_string() || path->as_string().empty())
      throw InputError(where, "the frame has no 'file_path'");
    DatasetFrame fr;
    fr.image_path = find_image(dir, path->as_string(), where);
    fr.world_from_camera = read_pose(f, where);
    Intrinsics k = read_intrinsics(f, top, where);

    int img_w = k.width, img_h = k.height;
    if (!options.load_images && (img_w <= 0 || img_h <= 0)) {
      // No pixels wanted, but the focal length from an angle needs the size: the header has it.
      std::tie(img_w, img_h) = read_image_size(fr.image_path);
    }
    if (options.load_images) {
      load_frame_pixels(fr, options, k.width, k.height, where);
      img_w = fr.rgb.width();
      img_h = fr.rgb.height();
      if (!fr.alpha.empty()) out.has_alpha = true;
    }
    if (img_w <= 0 || img_h <= 0)
      throw InputError(where, "the image size is unknown: give 'w' and 'h' or load the images");
    // Focal lengths from angles; a missing fy equals fx (square pixels); the principal point
    // defaults to the centre.
    if (k.fx < 0) k.fx = 0.5 * img_w / std::tan(-k.fx / 2);
    if (k.fy < 0) k.fy = 0.5 * img_h / std::tan(-k.fy / 2);
    if (k.fx == 0 && k.fy == 0)
      throw InputError(where, "no intrinsics: give camera_angle_x or fl_x (top level or per frame)");
    if (k.fx == 0) k.fx = k.fy;
    if (k.fy == 0) k.fy = k.fx;
    if (k.cx == 0) k.cx = 0.5 * img_w;
    if (k.cy == 0) k.cy = 0.5 * img_h;
    k.width = img_w;
    k.height = img_h;
    fr.intrinsics = k;
    out.frames.push_back(std::move(fr));
  }
  return out;
}

}  // namespace nrlab::datasets
