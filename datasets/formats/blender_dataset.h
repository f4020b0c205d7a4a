// The Blender / instant-ngp multi-view format (NeRF-synthetic's transforms_{train,val,test}.json
// and instant-ngp's transforms.json): per-split camera-to-world matrices in the OpenGL
// convention, intrinsics from camera_angle_x (and _y) or fl_x/fl_y/cx/cy/w/h at the top level
// or per frame, aabb_scale, images as PNG/JPEG (sRGB) or EXR, RGBA composited over an explicit
// background colour. Good enough for the data users bring, and strict about what is wrong.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "core/base/json.h"
#include "core/image/image.h"
#include "core/math/transform.h"

namespace nrlab::datasets {

/// Pinhole intrinsics in pixels (principal point from the image's top-left corner).
struct Intrinsics {
  double fx = 0, fy = 0, cx = 0, cy = 0;
  int width = 0, height = 0;
};

struct DatasetFrame {
  std::filesystem::path image_path;
  Transform world_from_camera;  ///< OpenGL convention: x right, y up, looking down -z
  Intrinsics intrinsics;
  /// RGB in display (sRGB-encoded) values in [0, 1], composited over the background when the
  /// file has alpha; 3 channels. Empty unless images were loaded.
  Image rgb;
  /// The file's alpha (coverage), 1 channel; empty when the file has none.
  Image alpha;
};

struct LoadOptions {
  bool load_images = true;
  /// The colour RGBA images are composited over (NeRF-synthetic: white).
  Vec3f background{1.f, 1.f, 1.f};
};

struct MultiViewSplit {
  std::filesystem::path transforms;  ///< the JSON file read
  std::string split;                 ///< "train", "val", "test" (or "all" for transforms.json)
  std::vector<DatasetFrame> frames;
  double aabb_scale = 1;             ///< instant-ngp's scene extent hint (power of two)
  bool has_alpha = false;            ///< some image had an alpha channel
  Vec3f background{1.f, 1.f, 1.f};
};

/// A camera-to-world matrix as the format stores it: 4 rows of 4 numbers.
Json transform_matrix_json(const Transform& world_from_camera);
/// One frame of the format with its own intrinsics (fl_x, fl_y, cx, cy, w, h), which every
/// writer of per-frame cameras uses (`nrlab colmap`).
Json frame_json(const std::string& file_path, const Transform& world_from_camera, const Intrinsics& k);

/// The pixels of `frame.image_path` as every loader keeps them: display (sRGB-encoded) values
/// (EXR converted from linear), composited over `options.background` when the file has alpha
/// (kept in `frame.alpha`). InputError naming the file (or `where`) when it is missing,
/// unreadable, holds NaN or Inf, or is not `width` x `height` (0: any size).
void load_frame_pixels(DatasetFrame& frame, const LoadOptions& options, int width, int height,
                       const std::string& where);

/// Reads one split of a dataset folder: `root`/transforms_SPLIT.json, or `root`/transforms.json
/// when that does not exist (every frame, split "all"). `root` may also name the JSON file.
/// InputError naming the file (and frame) for: a missing or malformed file, no frames, a
/// frame without file_path or transform_matrix, a matrix that is not 4x4 finite numbers or not
/// rigid-plus-scale, missing intrinsics, an image that is missing, unreadable, of another size
/// than its intrinsics say, or holding NaN or Inf.
MultiViewSplit load_blender_split(const std::filesystem::path& root, const std::string& split,
                                  const LoadOptions& options = {});

}  // namespace nrlab::datasets
