// MTL materials for the OBJ loader, their mapping to nrlab material types (see obj_loader.h),
// and image files for map_Kd through OpenImageIO.
#include <charconv>
#include <cmath>
#include <optional>
#include <set>

#include <OpenImageIO/imageio.h>

#include "core/base/format.h"
#include "core/base/log.h"
#include "core/base/strings.h"
#include "core/image/color.h"
#include "core/scene/obj_internal.h"

namespace nrlab::obj {

std::vector<std::string_view> tokenize(std::string_view line) {
  std::vector<std::string_view> tokens;
  size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && std::isspace(static_cast<unsigned char>(line[i]))) ++i;
    size_t start = i;
    while (i < line.size() && !std::isspace(static_cast<unsigned char>(line[i]))) ++i;
    if (i > start) tokens.push_back(line.substr(start, i - start));
  }
  return tokens;
}

float parse_float(std::string_view s, const SourceLocation& where) {
  float v = 0;
  const char* begin = s.data();
  if (!s.empty() && s.front() == '+') ++begin;  // from_chars rejects a leading '+'
  auto [end, ec] = std::from_chars(begin, s.data() + s.size(), v);
  if (ec != std::errc() || end != s.data() + s.size() || !std::isfinite(v))
    throw InputError(where, format("'{}' is not a finite number", s));
  return v;
}

long parse_int(std::string_view s, const SourceLocation& where) {
  long v = 0;
  auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (ec != std::errc() || end != s.data() + s.size())
    throw InputError(where, format("'{}' is not an integer", s));
  return v;
}

namespace {

/// The raw MTL statements of one material, converted by finish() once the material ends.
struct RawMtl {
  std::string name;
  Rgb kd{0.8f}, ks{0.f}, ke{0.f};
  std::optional<float> ns, ni;
  float d = 1.f;
  std::optional<long> illum;
  fs::path map_kd;
  SourceLocation where, map_kd_where;
};

MtlMaterial finish(const RawMtl& r) {
  MtlMaterial out;
  Material& m = out.material;
  m.name = r.name;
  m.double_sided = true;  // OBJ has no notion of back faces
  m.emission = r.ke;
  const long illum = r.illum.value_or(-1);
  const bool glass = illum == 4 || illum == 6 || illum == 7 || illum == 9;
  if (glass) {
    m.type = MaterialType::Dielectric;
    m.ior = r.ni.value_or(1.5f);
    m.roughness = 0.f;
    m.base_color = Rgb(1.f);
    if (m.ior < 1.f)
      throw InputError(r.where, format("material '{}': Ni {} is below 1 for a glass (illum {})",
                                       r.name, m.ior, illum));
  } else if ((illum == 3 || illum == 5) && max_component(r.kd) == 0) {
    m.type = MaterialType::Mirror;
    m.base_color = max_component(r.ks) > 0 ? r.ks : Rgb(1.f);
  } else if (max_component(r.ks) > 0 && illum != 0 && illum != 1) {
    m.type = MaterialType::Phong;
    m.base_color = r.kd;
    m.specular = r.ks;
    if (r.ns) m.exponent = *r.ns;
  } else {
    m.type = MaterialType::Diffuse;
    m.base_color = r.kd;
  }
  if (!glass && r.d < 1.f) {
    m.alpha = r.d;
    m.alpha_mode = Material::AlphaMode::Blend;
  }
  out.map_kd = r.map_kd;
  out.map_kd_where = r.map_kd_where;
  return out;
}

Rgb parse_rgb(const std::vector<std::string_view>& t, const SourceLocation& where) {
  if (t.size() == 2) return Rgb(parse_float(t[1], where));  // one value: grey
  if (t.size() != 4) throw InputError(where, format("'{}' needs 1 or 3 numbers", t[0]));
  if (t[1] == "spectral" || t[1] == "xyz")
    throw InputError(where, format("'{} {}' is not supported", t[0], t[1]));
  return {parse_float(t[1], where), parse_float(t[2], where), parse_float(t[3], where)};
}

float parse_scalar(const std::vector<std::string_view>& t, const SourceLocation& where) {
  if (t.size() != 2) throw InputError(where, format("'{}' needs one number", t[0]));
  return parse_float(t[1], where);
}

/// The file name of a map_* statement: everything after the options (tokens from '-name' up
/// to the next non-numeric token), so names with spaces survive.
std::string map_file(std::string_view line, const std::vector<std::string_view>& t,
                     const SourceLocation& where) {
  size_t i = 1;
  while (i < t.size() && t[i].size() > 1 && t[i][0] == '-') {
    ++i;
    while (i + 1 < t.size() && (std::isdigit(static_cast<unsigned char>(t[i][0])) ||
                                t[i][0] == '-' || t[i][0] == '.' || t[i] == "on" || t[i] == "off"))
      ++i;
  }
  if (i >= t.size()) throw InputError(where, format("'{}' has no file name", t[0]));
  if (i > 1) log_warn("{}: texture options of '{}' are ignored", where.to_string(), t[0]);
  return std::string(trim(line.substr(static_cast<size_t>(t[i].data() - line.data()))));
}

}  // namespace

void read_mtl(const fs::path& file, const SourceLocation& where,
              std::map<std::string, MtlMaterial>& out) {
  std::error_code ec;
  if (!fs::is_regular_file(file, ec))
    throw InputError(where, format("material library '{}' not found", file.string()));
  const std::string text = read_file(file);
  std::optional<RawMtl> current;
  std::set<std::string> warned;
  auto flush = [&] {
    if (current) out[current->name] = finish(*current);
  };
  for_each_statement(
      text, [&](std::string_view line, const std::vector<std::string_view>& t, int line_no) {
        const SourceLocation at{file.string(), line_no};
        const std::string key = to_lower(t[0]);

        if (key == "newmtl") {
          flush();
          if (t.size() < 2) throw InputError(at, "newmtl needs a name");
          current = RawMtl{};
          current->name =
              std::string(trim(line.substr(static_cast<size_t>(t[1].data() - line.data()))));
          current->where = at;
          return;
        }
        if (!current) throw InputError(at, format("'{}' before the first newmtl", t[0]));
        RawMtl& r = *current;
        if (key == "kd")
          r.kd = parse_rgb(t, at);
        else if (key == "ks")
          r.ks = parse_rgb(t, at);
        else if (key == "ke")
          r.ke = parse_rgb(t, at);
        else if (key == "ns")
          r.ns = parse_scalar(t, at);
        else if (key == "ni")
          r.ni = parse_scalar(t, at);
        else if (key == "d")
          r.d = parse_scalar(t, at);
        else if (key == "tr")
          r.d = 1.f - parse_scalar(t, at);
        else if (key == "illum") {
          if (t.size() != 2) throw InputError(at, "illum needs one integer");
          r.illum = parse_int(t[1], at);
        } else if (key == "map_kd") {
          r.map_kd = resolve_relative(map_file(line, t, at), file);
          r.map_kd_where = at;
        } else if (key == "ka" || key == "tf") {
          // Ambient colour and transmission filter have no counterpart in nrlab's materials.
        } else if (warned.insert(key).second) {
          log_warn("{}: MTL statement '{}' is not supported and is ignored", at.to_string(), t[0]);
        }
        if ((key == "d" || key == "tr") && !(r.d >= 0.f && r.d <= 1.f))
          throw InputError(at, format("dissolve {} is not in [0, 1]", r.d));
      });
  flush();
}

Texture load_texture_file(const fs::path& file, bool srgb, const SourceLocation& where) {
  std::error_code ec;
  if (!fs::is_regular_file(file, ec))
    throw InputError(where, format("texture '{}' not found", file.string()));
  auto in = OIIO::ImageInput::open(file.string());
  if (!in)
    throw InputError(where,
                     format("cannot read texture '{}': {}", file.string(), OIIO::geterror()));
  const OIIO::ImageSpec& spec = in->spec();
  const int nc = std::min(spec.nchannels, 4);
  std::vector<float> pixels(static_cast<size_t>(spec.width) * static_cast<size_t>(spec.height) *
                            static_cast<size_t>(nc));
  if (!in->read_image(0, 0, 0, nc, OIIO::TypeDesc::FLOAT, pixels.data()))
    throw InputError(where, format("cannot read texture '{}': {}", file.string(), in->geterror()));
  // Integer files hold sRGB-encoded colour; float files (EXR, HDR) are linear.
  const bool decode = srgb && (spec.format.basetype == OIIO::TypeDesc::UINT8 ||
                               spec.format.basetype == OIIO::TypeDesc::UINT16);
  const bool alpha = nc == 2 || nc == 4;
  auto image = std::make_shared<Image>(spec.width, spec.height, alpha ? 4 : 3);
  const int n_colour = nc >= 3 ? 3 : 1;
  for (int y = 0; y < spec.height; ++y)
    for (int x = 0; x < spec.width; ++x) {
      const float* p = &pixels[(static_cast<size_t>(y) * static_cast<size_t>(spec.width) +
                                static_cast<size_t>(x)) *
                               static_cast<size_t>(nc)];
      for (int c = 0; c < 3; ++c) {
        float v = p[n_colour == 3 ? c : 0];
        image->at(x, y, c) = decode ? srgb_to_linear(v) : v;
      }
      if (alpha) image->at(x, y, 3) = p[nc - 1];
    }
  Texture tex;
  tex.name = file.filename().string();
  tex.image = std::move(image);
  tex.source = file.string();
  return tex;
}

}  // namespace nrlab::obj
