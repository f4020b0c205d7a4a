// COLMAP model files, text and binary (the layouts of COLMAP 3.x's reconstruction.cc):
//   cameras   CAMERA_ID MODEL WIDTH HEIGHT PARAMS[]
//   images    IMAGE_ID QW QX QY QZ TX TY TZ CAMERA_ID NAME, then a line of (X, Y, POINT3D_ID)
//   points3D  POINT3D_ID X Y Z R G B ERROR, then (IMAGE_ID, POINT2D_IDX) pairs
// Binary files are little-endian: a uint64 record count, then per record the same fields
// (camera id uint32, model int32, width and height uint64, params double; image id uint32,
// 7 doubles, camera id uint32, a NUL-terminated name, a uint64 keypoint count, per keypoint
// 2 doubles and a uint64 point id (2^64 - 1: none); point id uint64, 3 doubles, 3 bytes, a
// double, a uint64 track length, per element 2 uint32).
#include "datasets/formats/colmap_model.h"

#include <bit>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <limits>
#include <sstream>

#include "core/base/error.h"
#include "core/base/format.h"
#include "core/base/fs.h"

namespace nrlab::datasets {

namespace fs = std::filesystem;

namespace {

static_assert(std::endian::native == std::endian::little, "the binary reader assumes little-endian");

constexpr uint64_t kInvalidPoint = std::numeric_limits<uint64_t>::max();

/// Parameter count of a model id (COLMAP's list, fisheyes included, for the error message).
int param_count(int model_id) {
  switch (model_id) {
    case 0: return 3;
    case 1: return 4;
    case 2: return 4;
    case 3: return 5;
    case 4: return 8;
    default: return -1;
  }
}

int model_id_from_name(const std::string& name) {
  for (int id = 0; id <= 10; ++id)
    if (colmap_model_name(id) == name) return id;
  return -1;
}

ColmapCameraModel checked_model(int model_id, const std::string& where) {
  if (param_count(model_id) < 0) {
    const std::string name = colmap_model_name(model_id);
    throw InputError(
        where, name == "unknown"
                   ? format("unknown camera model id {}", model_id)
                   : format("camera model {} (id {}) is not supported: nrlab reads SIMPLE_PINHOLE, "
                            "PINHOLE, SIMPLE_RADIAL, RADIAL and OPENCV (undistort the images with "
                            "`colmap image_undistorter` to get PINHOLE)",
                            name, model_id));
  }
  return static_cast<ColmapCameraModel>(model_id);
}

void check_finite(double v, const std::string& where, const char* what) {
  if (!std::isfinite(v)) throw InputError(where, format("{} is not a finite number", what));
}

void check_camera(const ColmapCamera& c, const std::string& where) {
  if (c.width <= 0 || c.height <= 0)
    throw InputError(where, format("image size {}x{} must be positive", c.width, c.height));
  for (double p : c.params) check_finite(p, where, "a camera parameter");
  if (!(c.params[0] > 0) || ((c.model == ColmapCameraModel::Pinhole || c.model == ColmapCameraModel::OpenCv) &&
                             !(c.params[1] > 0)))
    throw InputError(where, "the focal length must be positive");
}

void check_image_pose(ColmapImage& im, const std::array<double, 7>& v, const std::string& where) {
  for (double x : v) check_finite(x, where, "a pose value");
  Eigen::Quaterniond q(v[0], v[1], v[2], v[3]);
  const double n = q.norm();
  // COLMAP writes normalized quaternions with 17 significant digits; text written by other
  // tools keeps fewer. Far from unit length means the numbers are not a rotation.
  if (std::abs(n - 1) > 1e-3)
    throw InputError(where, format("the quaternion (qw, qx, qy, qz) has norm {:.6g}, not 1", n));
  q.normalize();
  im.camera_from_world_rotation = q;
  im.camera_from_world_translation = Eigen::Vector3d(v[4], v[5], v[6]);
}

// --- Binary --------------------------------------------------------------------------------

class BinaryReader {
 public:
  explicit BinaryReader(const fs::path& path) : m_path(path.string()), m_data(read_file(path)) {}

  template <class T>
  T read(const std::string& what) {
    T v;
    need(sizeof(T), what);
    std::memcpy(&v, m_data.data() + m_pos, sizeof(T));
    m_pos += sizeof(T);
    return v;
  }
  std::string read_name(const std::string& what) {
    const size_t end = m_data.find('\0', m_pos);
    if (end == std::string::npos)
      throw InputError(m_path, format("truncated: {} has no terminating NUL (the file ends at byte {})",
                                      what, m_data.size()));
    std::string s = m_data.substr(m_pos, end - m_pos);
    m_pos = end + 1;
    return s;
  }
  /// A record count, checked against the bytes left (each record takes at least min_bytes).
  uint64_t read_count(const std::string& what, size_t min_bytes) {
    const uint64_t n = read<uint64_t>(what);
    if (n > (m_data.size() - m_pos) / std::max<size_t>(min_bytes, 1))
      throw InputError(m_path, format("corrupt: {} is {}, more than the {} bytes left can hold", what,
                                      n, m_data.size() - m_pos));
    return n;
  }
  void expect_end() const {
    if (m_pos != m_data.size())
      throw InputError(m_path, format("corrupt: {} bytes after the last record", m_data.size() - m_pos));
  }
  const std::string& path() const { return m_path; }

 private:
  void need(size_t n, const std::string& what) const {
    if (m_data.size() - m_pos < n)
      throw InputError(m_path, format("truncated: the file ends at byte {} inside {}", m_data.size(), what));
  }
  std::string m_path;
  std::string m_data;
  size_t m_pos = 0;
};

void read_cameras_binary(const fs::path& path, ColmapModel& m) {
  BinaryReader r(path);
  const uint64_t n = r.read_count("the camera count", 24);
  for (uint64_t i = 0; i < n; ++i) {
    const std::string rec = format("camera record {}", i);
    ColmapCamera c;
    c.id = r.read<uint32_t>(rec);
    const std::string where = format("{}: camera {}", r.path(), c.id);
    c.model = checked_model(r.read<int32_t>(rec), where);
    const uint64_t w = r.read<uint64_t>(rec), h = r.read<uint64_t>(rec);
    if (w > (1u << 20) || h > (1u << 20))
      throw InputError(where, format("image size {}x{} is not plausible (corrupt file?)", w, h));
    c.width = static_cast<int>(w);
    c.height = static_cast<int>(h);
    c.params.resize(static_cast<size_t>(param_count(static_cast<int>(c.model))));
    for (double& p : c.params) p = r.read<double>(rec);
    check_camera(c, where);
    if (!m.cameras.emplace(c.id, c).second) throw InputError(where, "camera id appears twice");
  }
  r.expect_end();
}

void read_images_binary(const fs::path& path, ColmapModel& m) {
  BinaryReader r(path);
  const uint64_t n = r.read_count("the image count", 64 + 1 + 8);
  for (uint64_t i = 0; i < n; ++i) {
    const std::string rec = format("image record {}", i);
    ColmapImage im;
    im.id = r.read<uint32_t>(rec);
    const std::string where = format("{}: image {}", r.path(), im.id);
    std::array<double, 7> v{};
    for (double& x : v) x = r.read<double>(rec);
    check_image_pose(im, v, where);
    im.camera_id = r.read<uint32_t>(rec);
    im.name = r.read_name(rec + "'s name");
    const uint64_t k = r.read_count(rec + "'s keypoint count", 24);
    im.xys.resize(k);
    im.point3d_ids.resize(k);
    for (uint64_t j = 0; j < k; ++j) {
      const double x = r.read<double>(rec), y = r.read<double>(rec);
      check_finite(x, where, "a keypoint coordinate");
      check_finite(y, where, "a keypoint coordinate");
      im.xys[j] = {x, y};
      const uint64_t pid = r.read<uint64_t>(rec);
      im.point3d_ids[j] = pid == kInvalidPoint ? -1 : static_cast<int64_t>(pid);
    }
    if (!m.images.emplace(im.id, std::move(im)).second) throw InputError(where, "image id appears twice");
  }
  r.expect_end();
}

void read_points_binary(const fs::path& path, ColmapModel& m) {
  BinaryReader r(path);
  const uint64_t n = r.read_count("the point count", 8 + 24 + 3 + 8 + 8);
  for (uint64_t i = 0; i < n; ++i) {
    const std::string rec = format("point record {}", i);
    ColmapPoint p;
    p.id = r.read<uint64_t>(rec);
    const std::string where = format("{}: point {}", r.path(), p.id);
    for (int d = 0; d < 3; ++d) {
      p.xyz[d] = r.read<double>(rec);
      check_finite(p.xyz[d], where, "a coordinate");
    }
    for (auto& c : p.rgb) c = r.read<uint8_t>(rec);
    p.error = r.read<double>(rec);
    check_finite(p.error, where, "the error");
    const uint64_t t = r.read_count(rec + "'s track length", 8);
    p.track.resize(t);
    for (auto& e : p.track) {
      e.image_id = r.read<uint32_t>(rec);
      e.point2d_index = r.read<uint32_t>(rec);
    }
    if (!m.points.emplace(p.id, std::move(p)).second) throw InputError(where, "point id appears twice");
  }
  r.expect_end();
}

// --- Text ----------------------------------------------------------------------------------

std::string trim(const std::string& s) {
  const size_t b = s.find_first_not_of(" \t\r\n");
  if (b == std::string::npos) return "";
  const size_t e = s.find_last_not_of(" \t\r\n");
  return s.substr(b, e - b + 1);
}

/// Splits a line into tokens, reading numbers strictly (the whole token must parse).
class Tokens {
 public:
  Tokens(const std::string& line, SourceLocation where) : m_where(std::move(where)) {
    std::istringstream in(line);
    std::string t;
    while (in >> t) m_tokens.push_back(t);
  }
  size_t size() const { return m_tokens.size(); }
  size_t left() const { return m_tokens.size() - m_next; }
  const std::string& next_token(const char* what) {
    if (m_next >= m_tokens.size()) throw InputError(m_where, format("the line ends before {}", what));
    return m_tokens[m_next++];
  }
  double number(const char* what) {
    const std::string& t = next_token(what);
    char* end = nullptr;
    const double v = std::strtod(t.c_str(), &end);
    if (end == t.c_str() || *end != '\0') throw InputError(m_where, format("{} '{}' is not a number", what, t));
    if (!std::isfinite(v)) throw InputError(m_where, format("{} is {}, not a finite number", what, t));
    return v;
  }
  int64_t integer(const char* what) {
    const std::string& t = next_token(what);
    char* end = nullptr;
    errno = 0;
    const long long v = std::strtoll(t.c_str(), &end, 10);
    if (end == t.c_str() || *end != '\0' || errno == ERANGE)
      throw InputError(m_where, format("{} '{}' is not an integer", what, t));
    return v;
  }
  uint32_t id(const char* what) {
    const int64_t v = integer(what);
    if (v < 0 || v > std::numeric_limits<uint32_t>::max())
      throw InputError(m_where, format("{} {} is out of range", what, v));
    return static_cast<uint32_t>(v);
  }
  /// The rest of the line joined by single spaces (image names may contain spaces).
  std::string rest(const char* what) {
    if (m_next >= m_tokens.size()) throw InputError(m_where, format("the line ends before {}", what));
    std::string s = m_tokens[m_next++];
    while (m_next < m_tokens.size()) s += " " + m_tokens[m_next++];
    return s;
  }
  void expect_end() const {
    if (m_next != m_tokens.size())
      throw InputError(m_where, format("unexpected '{}' after the last value", m_tokens[m_next]));
  }
  const SourceLocation& where() const { return m_where; }

 private:
  SourceLocation m_where;
  std::vector<std::string> m_tokens;
  size_t m_next = 0;
};

std::vector<std::string> file_lines(const fs::path& path) {
  std::vector<std::string> lines;
  std::istringstream in(read_file(path));
  std::string line;
  while (std::getline(in, line)) lines.push_back(line);
  return lines;
}

bool skip(const std::string& line) {
  const std::string t = trim(line);
  return t.empty() || t[0] == '#';
}

void read_cameras_text(const fs::path& path, ColmapModel& m) {
  const auto lines = file_lines(path);
  for (size_t i = 0; i < lines.size(); ++i) {
    if (skip(lines[i])) continue;
    Tokens t(lines[i], {path.string(), static_cast<int>(i + 1)});
    ColmapCamera c;
    c.id = t.id("CAMERA_ID");
    const std::string model = t.next_token("MODEL");
    const int model_id = model_id_from_name(model);
    const std::string where = t.where().to_string() + format(": camera {}", c.id);
    if (model_id < 0) throw InputError(where, format("unknown camera model '{}'", model));
    c.model = checked_model(model_id, where);
    c.width = static_cast<int>(t.integer("WIDTH"));
    c.height = static_cast<int>(t.integer("HEIGHT"));
    const int np = param_count(model_id);
    if (static_cast<int>(t.left()) != np)
      throw InputError(where, format("{} takes {} parameters, the line has {}", model, np, t.left()));
    for (int k = 0; k < np; ++k) c.params.push_back(t.number("a parameter"));
    check_camera(c, where);
    if (!m.cameras.emplace(c.id, c).second) throw InputError(where, "camera id appears twice");
  }
}

void read_images_text(const fs::path& path, ColmapModel& m) {
  const auto lines = file_lines(path);
  for (size_t i = 0; i < lines.size(); ++i) {
    if (skip(lines[i])) continue;
    Tokens t(lines[i], {path.string(), static_cast<int>(i + 1)});
    ColmapImage im;
    im.id = t.id("IMAGE_ID");
    const std::string where = t.where().to_string() + format(": image {}", im.id);
    std::array<double, 7> v{};
    const char* names[7] = {"QW", "QX", "QY", "QZ", "TX", "TY", "TZ"};
    for (int k = 0; k < 7; ++k) v[size_t(k)] = t.number(names[k]);
    check_image_pose(im, v, where);
    im.camera_id = t.id("CAMERA_ID");
    im.name = t.rest("NAME");
    // The keypoint line follows directly (COLMAP writes it even when it is empty).
    ++i;
    if (i < lines.size()) {
      Tokens k(lines[i], {path.string(), static_cast<int>(i + 1)});
      if (k.size() % 3 != 0)
        throw InputError(k.where(), format("image {}: keypoints come as X Y POINT3D_ID triples; the "
                                           "line has {} values",
                                           im.id, k.size()));
      while (k.left() > 0) {
        const double x = k.number("X"), y = k.number("Y");
        const int64_t pid = k.integer("POINT3D_ID");
        if (pid < -1) throw InputError(k.where(), format("POINT3D_ID {} is negative", pid));
        im.xys.emplace_back(x, y);
        im.point3d_ids.push_back(pid);
      }
    }
    if (!m.images.emplace(im.id, std::move(im)).second) throw InputError(where, "image id appears twice");
  }
}

void read_points_text(const fs::path& path, ColmapModel& m) {
  const auto lines = file_lines(path);
  for (size_t i = 0; i < lines.size(); ++i) {
    if (skip(lines[i])) continue;
    Tokens t(lines[i], {path.string(), static_cast<int>(i + 1)});
    ColmapPoint p;
    const int64_t id = t.integer("POINT3D_ID");
    if (id < 0) throw InputError(t.where(), format("POINT3D_ID {} is negative", id));
    p.id = static_cast<uint64_t>(id);
    p.xyz = {t.number("X"), t.number("Y"), t.number("Z")};
    for (auto& c : p.rgb) {
      const int64_t v = t.integer("a colour");
      if (v < 0 || v > 255) throw InputError(t.where(), format("colour {} is outside [0, 255]", v));
      c = static_cast<uint8_t>(v);
    }
    p.error = t.number("ERROR");
    if (t.left() % 2 != 0)
      throw InputError(t.where(), "the track comes as IMAGE_ID POINT2D_IDX pairs; one is cut off");
    while (t.left() > 0) {
      ColmapPoint::TrackElement e;
      e.image_id = t.id("IMAGE_ID");
      e.point2d_index = t.id("POINT2D_IDX");
      p.track.push_back(e);
    }
    const std::string where = t.where().to_string();
    if (!m.points.emplace(p.id, std::move(p)).second) throw InputError(where, "point id appears twice");
  }
}

/// References between the files: every image's camera, every track element's image and
/// keypoint, and keypoints naming a point that exists.
void check_references(const ColmapModel& m, const std::string& ext) {
  const std::string images = (m.folder / ("images" + ext)).string();
  const std::string points = (m.folder / ("points3D" + ext)).string();
  for (const auto& [id, im] : m.images)
    if (!m.cameras.count(im.camera_id))
      throw InputError(images, format("image {} ('{}') names camera {}, which cameras{} does not hold",
                                      id, im.name, im.camera_id, ext));
  for (const auto& [id, p] : m.points)
    for (const auto& e : p.track) {
      auto it = m.images.find(e.image_id);
      if (it == m.images.end())
        throw InputError(points, format("point {}: its track names image {}, which is not in images{}",
                                        id, e.image_id, ext));
      if (e.point2d_index >= it->second.xys.size())
        throw InputError(points, format("point {}: its track names keypoint {} of image {}, which has {}",
                                        id, e.point2d_index, e.image_id, it->second.xys.size()));
    }
}

// --- Writers -------------------------------------------------------------------------------

std::string number_text(double v) { return format("{:.17g}", v); }

template <class T>
void put(std::string& out, T v) {
  char b[sizeof(T)];
  std::memcpy(b, &v, sizeof(T));
  out.append(b, sizeof(T));
}

}  // namespace

std::string colmap_model_name(int model_id) {
  static const char* kNames[] = {"SIMPLE_PINHOLE", "PINHOLE",        "SIMPLE_RADIAL",
                                 "RADIAL",         "OPENCV",         "OPENCV_FISHEYE",
                                 "FULL_OPENCV",    "FOV",            "SIMPLE_RADIAL_FISHEYE",
                                 "RADIAL_FISHEYE", "THIN_PRISM_FISHEYE"};
  return model_id >= 0 && model_id <= 10 ? kNames[model_id] : "unknown";
}

std::string ColmapModel::description() const {
  return format("{} cameras, {} images, {} points ({})", cameras.size(), images.size(),
                points.size(), binary ? "binary" : "text");
}

ColmapModel read_colmap_model(const fs::path& folder) {
  if (!fs::is_directory(folder))
    throw InputError(folder.string(), "not a folder (expected a COLMAP model: cameras, images, points3D)");
  ColmapModel m;
  m.folder = folder;
  m.binary = fs::exists(folder / "cameras.bin");
  const std::string ext = m.binary ? ".bin" : ".txt";
  for (const char* name : {"cameras", "images"})
    if (!fs::exists(folder / (name + ext)))
      throw InputError((folder / (name + ext)).string(),
                       m.binary || fs::exists(folder / "cameras.txt")
                           ? "missing (the model's other files are here)"
                           : "no COLMAP model here (cameras.bin or cameras.txt)");
  const fs::path points = folder / ("points3D" + ext);
  if (m.binary) {
    read_cameras_binary(folder / "cameras.bin", m);
    read_images_binary(folder / "images.bin", m);
    if (fs::exists(points)) read_points_binary(points, m);
  } else {
    read_cameras_text(folder / "cameras.txt", m);
    read_images_text(folder / "images.txt", m);
    if (fs::exists(points)) read_points_text(points, m);
  }
  check_references(m, ext);
  return m;
}

void write_colmap_model_text(const ColmapModel& m, const fs::path& folder) {
  fs::create_directories(folder);
  std::string cams = "# Camera list with one line of data per camera:\n"
                     "#   CAMERA_ID, MODEL, WIDTH, HEIGHT, PARAMS[]\n";
  cams += format("# Number of cameras: {}\n", m.cameras.size());
  for (const auto& [id, c] : m.cameras) {
    cams += format("{} {} {} {}", id, colmap_model_name(static_cast<int>(c.model)), c.width, c.height);
    for (double p : c.params) cams += " " + number_text(p);
    cams += "\n";
  }
  write_file_atomic(folder / "cameras.txt", cams);
  std::string ims = "# Image list with two lines of data per image:\n"
                    "#   IMAGE_ID, QW, QX, QY, QZ, TX, TY, TZ, CAMERA_ID, NAME\n"
                    "#   POINTS2D[] as (X, Y, POINT3D_ID)\n";
  ims += format("# Number of images: {}\n", m.images.size());
  for (const auto& [id, im] : m.images) {
    const auto& q = im.camera_from_world_rotation;
    const auto& t = im.camera_from_world_translation;
    ims += format("{} {} {} {} {} {} {} {} {} {}\n", id, number_text(q.w()), number_text(q.x()),
                  number_text(q.y()), number_text(q.z()), number_text(t.x()), number_text(t.y()),
                  number_text(t.z()), im.camera_id, im.name);
    for (size_t k = 0; k < im.xys.size(); ++k)
      ims += format("{}{} {} {}", k ? " " : "", number_text(im.xys[k].x()), number_text(im.xys[k].y()),
                    im.point3d_ids[k]);
    ims += "\n";
  }
  write_file_atomic(folder / "images.txt", ims);
  std::string pts = "# 3D point list with one line of data per point:\n"
                    "#   POINT3D_ID, X, Y, Z, R, G, B, ERROR, TRACK[] as (IMAGE_ID, POINT2D_IDX)\n";
  pts += format("# Number of points: {}\n", m.points.size());
  for (const auto& [id, p] : m.points) {
    pts += format("{} {} {} {} {} {} {} {}", id, number_text(p.xyz.x()), number_text(p.xyz.y()),
                  number_text(p.xyz.z()), int(p.rgb[0]), int(p.rgb[1]), int(p.rgb[2]),
                  number_text(p.error));
    for (const auto& e : p.track) pts += format(" {} {}", e.image_id, e.point2d_index);
    pts += "\n";
  }
  write_file_atomic(folder / "points3D.txt", pts);
}

void write_colmap_model_binary(const ColmapModel& m, const fs::path& folder) {
  fs::create_directories(folder);
  std::string cams;
  put<uint64_t>(cams, m.cameras.size());
  for (const auto& [id, c] : m.cameras) {
    put<uint32_t>(cams, id);
    put<int32_t>(cams, static_cast<int32_t>(c.model));
    put<uint64_t>(cams, static_cast<uint64_t>(c.width));
    put<uint64_t>(cams, static_cast<uint64_t>(c.height));
    for (double p : c.params) put<double>(cams, p);
  }
  write_file_atomic(folder / "cameras.bin", cams);
  std::string ims;
  put<uint64_t>(ims, m.images.size());
  for (const auto& [id, im] : m.images) {
    put<uint32_t>(ims, id);
    const auto& q = im.camera_from_world_rotation;
    for (double v : {q.w(), q.x(), q.y(), q.z()}) put<double>(ims, v);
    for (int d = 0; d < 3; ++d) put<double>(ims, im.camera_from_world_translation[d]);
    put<uint32_t>(ims, im.camera_id);
    ims += im.name;
    ims += '\0';
    put<uint64_t>(ims, im.xys.size());
    for (size_t k = 0; k < im.xys.size(); ++k) {
      put<double>(ims, im.xys[k].x());
      put<double>(ims, im.xys[k].y());
      put<uint64_t>(ims, im.point3d_ids[k] < 0 ? kInvalidPoint : static_cast<uint64_t>(im.point3d_ids[k]));
    }
  }
  write_file_atomic(folder / "images.bin", ims);
  std::string pts;
  put<uint64_t>(pts, m.points.size());
  for (const auto& [id, p] : m.points) {
    put<uint64_t>(pts, id);
    for (int d = 0; d < 3; ++d) put<double>(pts, p.xyz[d]);
    for (uint8_t c : p.rgb) put<uint8_t>(pts, c);
    put<double>(pts, p.error);
    put<uint64_t>(pts, p.track.size());
    for (const auto& e : p.track) {
      put<uint32_t>(pts, e.image_id);
      put<uint32_t>(pts, e.point2d_index);
    }
  }
  write_file_atomic(folder / "points3D.bin", pts);
}

}  // namespace nrlab::datasets
