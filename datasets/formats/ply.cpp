// PLY: a text header, then the elements' records in declaration order.
//   ply
//   format binary_little_endian 1.0
//   comment ...
//   element vertex 100
//   property float x
//   property list uchar int vertex_indices
//   end_header
// Binary records are the properties' values back to back, no padding; a list is its length
// (the count type) followed by that many items. Ascii records are one line each.
#include "datasets/formats/ply.h"

#include <algorithm>
#include <bit>
#include <cerrno>
#include <charconv>
#include <cstdint>
#include <cstring>
#include <fstream>

#include "core/base/check.h"
#include "core/base/error.h"
#include "core/base/format.h"
#include "core/base/fs.h"

namespace nrlab::datasets {

namespace fs = std::filesystem;

namespace {

enum class ScalarType { Int8, UInt8, Int16, UInt16, Int32, UInt32, Float32, Float64 };

struct TypeName {
  const char* name;
  ScalarType type;
};

constexpr TypeName kTypeNames[] = {
    {"char", ScalarType::Int8},       {"uchar", ScalarType::UInt8},
    {"short", ScalarType::Int16},     {"ushort", ScalarType::UInt16},
    {"int", ScalarType::Int32},       {"uint", ScalarType::UInt32},
    {"float", ScalarType::Float32},   {"double", ScalarType::Float64},
    {"int8", ScalarType::Int8},       {"uint8", ScalarType::UInt8},
    {"int16", ScalarType::Int16},     {"uint16", ScalarType::UInt16},
    {"int32", ScalarType::Int32},     {"uint32", ScalarType::UInt32},
    {"float32", ScalarType::Float32}, {"float64", ScalarType::Float64},
};

bool parse_type(std::string_view name, ScalarType& type) {
  for (const TypeName& t : kTypeNames)
    if (name == t.name) {
      type = t.type;
      return true;
    }
  return false;
}

/// Size and (integers) value range of each type, in ScalarType's order.
struct TypeInfo {
  size_t size;
  int64_t lo, hi;
};
constexpr TypeInfo kTypeInfo[] = {
    {1, -128, 127},     {1, 0, 255}, {2, -32768, 32767}, {2, 0, 65535}, {4, INT32_MIN, INT32_MAX},
    {4, 0, UINT32_MAX}, {4, 0, 0},   {8, 0, 0},
};

size_t type_size(ScalarType t) {
  return kTypeInfo[static_cast<int>(t)].size;
}
bool is_integer(ScalarType t) {
  return t != ScalarType::Float32 && t != ScalarType::Float64;
}

struct Property {
  std::string name;
  std::string type_name;  ///< as the header spells it
  ScalarType type = ScalarType::Float32;
  bool is_list = false;
  ScalarType count_type = ScalarType::UInt8;  ///< a list's length type
};

struct Element {
  std::string name;
  int64_t count = 0;
  std::vector<Property> properties;

  bool has_lists() const {
    return std::any_of(properties.begin(), properties.end(),
                       [](const Property& p) { return p.is_list; });
  }
  /// Bytes of a binary record without list items (its exact size when it has no lists).
  size_t min_binary_size() const {
    size_t n = 0;
    for (const Property& p : properties) n += type_size(p.is_list ? p.count_type : p.type);
    return n;
  }
};

enum class Encoding { Ascii, LittleEndian, BigEndian };

struct Header {
  Encoding encoding = Encoding::Ascii;
  std::string format;
  std::vector<Element> elements;
  std::vector<std::string> comments, obj_info;
  size_t body_offset = 0;  ///< the first byte after end_header's line
  int body_line = 1;       ///< the file line number of that byte (ascii messages)
};

/// Splits on spaces and tabs.
std::vector<std::string_view> tokens_of(std::string_view line) {
  std::vector<std::string_view> out;
  size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && (line[i] == ' ' || line[i] == '\t')) ++i;
    const size_t start = i;
    while (i < line.size() && line[i] != ' ' && line[i] != '\t') ++i;
    if (i > start) out.push_back(line.substr(start, i - start));
  }
  return out;
}

/// The text after a line's keyword (`comment` / `obj_info`), leading blanks removed.
std::string rest_of(std::string_view line, std::string_view keyword) {
  std::string_view rest = line.substr(line.find(keyword) + keyword.size());
  while (!rest.empty() && (rest.front() == ' ' || rest.front() == '\t')) rest.remove_prefix(1);
  return std::string(rest);
}

/// Reads lines one at a time (\n or \r\n), counting them.
class LineReader {
 public:
  LineReader(std::string_view data, size_t pos, int line)
      : m_data(data), m_pos(pos), m_line(line - 1) {}

  /// The next line without its ending; false at the end of the data.
  bool next(std::string_view& line) {
    if (m_pos >= m_data.size()) return false;
    size_t end = m_data.find('\n', m_pos);
    const size_t next = end == std::string_view::npos ? m_data.size() : end + 1;
    if (end == std::string_view::npos) end = m_data.size();
    line = m_data.substr(m_pos, end - m_pos);
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    m_pos = next;
    ++m_line;
    return true;
  }
  size_t pos() const { return m_pos; }
  int line() const { return m_line; }  ///< the number of the line last returned

 private:
  std::string_view m_data;
  size_t m_pos;
  int m_line;
};

std::string known_types() {
  return "char, uchar, short, ushort, int, uint, float, double, int8, uint8, int16, uint16, "
         "int32, uint32, float32, float64";
}

Header parse_header(std::string_view data, const std::string& file) {
  LineReader lines(data, 0, 1);
  std::string_view line;
  if (!lines.next(line) || line != "ply")
    throw InputError(file, "not a PLY file (its first line is not 'ply')");

  Header h;
  bool have_format = false;
  while (true) {
    if (!lines.next(line))
      throw InputError(file,
                       "the PLY header has no end_header line (truncated, or not a PLY file)");
    const SourceLocation where{file, lines.line()};
    const std::vector<std::string_view> t = tokens_of(line);
    if (t.empty()) continue;
    const std::string_view key = t[0];
    if (key == "end_header") break;
    if (key == "comment") {
      h.comments.push_back(rest_of(line, key));
    } else if (key == "obj_info") {
      h.obj_info.push_back(rest_of(line, key));
    } else if (key == "format") {
      if (have_format) throw InputError(where, "a second format line");
      if (t.size() != 3)
        throw InputError(where,
                         "expected 'format <ascii|binary_little_endian|binary_big_endian> 1.0'");
      if (t[1] == "ascii")
        h.encoding = Encoding::Ascii;
      else if (t[1] == "binary_little_endian")
        h.encoding = Encoding::LittleEndian;
      else if (t[1] == "binary_big_endian")
        h.encoding = Encoding::BigEndian;
      else
        throw InputError(where,
                         format("unknown format '{}' (PLY has ascii, binary_little_endian and "
                                "binary_big_endian)",
                                t[1]));
      if (t[2] != "1.0")
        throw InputError(where, format("format version '{}' is not supported (only 1.0)", t[2]));
      h.format = std::string(t[1]);
      have_format = true;
    } else if (key == "element") {
      Element e;
      const char* end = t.size() == 3 ? t[2].data() + t[2].size() : nullptr;
      if (t.size() != 3 || std::from_chars(t[2].data(), end, e.count).ptr != end || e.count < 0)
        throw InputError(where, "expected 'element <name> <count>' with a count >= 0");
      e.name = std::string(t[1]);
      for (const Element& o : h.elements)
        if (o.name == e.name) throw InputError(where, format("a second '{}' element", e.name));
      h.elements.push_back(std::move(e));
    } else if (key == "property") {
      if (h.elements.empty()) throw InputError(where, "a property before any element line");
      Property p;
      const bool list = t.size() >= 2 && t[1] == "list";
      if (t.size() != (list ? 5u : 3u))
        throw InputError(
            where,
            "expected 'property <type> <name>' or 'property list <count type> <type> <name>'");
      const std::string_view type = list ? t[3] : t[1];
      if (!parse_type(type, p.type))
        throw InputError(where,
                         format("unknown property type '{}' (PLY has {})", type, known_types()));
      if (list) {
        p.is_list = true;
        if (!parse_type(t[2], p.count_type) || !is_integer(p.count_type))
          throw InputError(where, format("list length type '{}' is not an integer type", t[2]));
      }
      p.type_name = std::string(type);
      p.name = std::string(t.back());
      Element& e = h.elements.back();
      for (const Property& o : e.properties)
        if (o.name == p.name)
          throw InputError(where,
                           format("element '{}' has a second property '{}'", e.name, p.name));
      e.properties.push_back(std::move(p));
    } else {
      throw InputError(where, format("unknown header keyword '{}'", key));
    }
  }
  if (!have_format) throw InputError(file, "the PLY header has no format line");
  h.body_offset = lines.pos();
  h.body_line = lines.line() + 1;
  return h;
}

// --- Binary ----------------------------------------------------------------------------------

template <class T>
T load(const char* p, bool swap) {
  if constexpr (sizeof(T) == 1) {
    T v;
    std::memcpy(&v, p, 1);
    return v;
  } else {
    using U = std::conditional_t<sizeof(T) == 2, uint16_t,
                                 std::conditional_t<sizeof(T) == 4, uint32_t, uint64_t>>;
    U u;
    std::memcpy(&u, p, sizeof(U));
    if (swap) {
      if constexpr (sizeof(U) == 2)
        u = __builtin_bswap16(u);
      else if constexpr (sizeof(U) == 4)
        u = __builtin_bswap32(u);
      else
        u = __builtin_bswap64(u);
    }
    return std::bit_cast<T>(u);
  }
}

/// Calls `f` with a value-initialized object of the C++ type of `t`.
template <class F>
decltype(auto) with_type(ScalarType t, F&& f) {
  switch (t) {
    case ScalarType::Int8: return f(int8_t{});
    case ScalarType::UInt8: return f(uint8_t{});
    case ScalarType::Int16: return f(int16_t{});
    case ScalarType::UInt16: return f(uint16_t{});
    case ScalarType::Int32: return f(int32_t{});
    case ScalarType::UInt32: return f(uint32_t{});
    case ScalarType::Float32: return f(float{});
    case ScalarType::Float64: break;
  }
  return f(double{});
}

double load_scalar(ScalarType t, const char* p, bool swap) {
  return with_type(t, [&](auto tag) { return static_cast<double>(load<decltype(tag)>(p, swap)); });
}

/// One property of `n` fixed-size records starting at `base`, `stride` bytes apart.
void decode_column(ScalarType t, const char* base, size_t stride, size_t n, bool swap, float* out) {
  with_type(t, [&](auto tag) {
    for (size_t i = 0; i < n; ++i)
      out[i] = static_cast<float>(load<decltype(tag)>(base + i * stride, swap));
  });
}

class BinaryBody {
 public:
  BinaryBody(std::string_view data, size_t pos, bool swap, const std::string& file)
      : m_data(data), m_pos(pos), m_swap(swap), m_file(file) {}

  /// Reads (vertex: into `out`'s columns) or skips element `e`.
  void read_element(const Element& e, PlyVertices* out) {
    if (e.properties.empty()) return;
    if (!e.has_lists()) return read_fixed(e, out);
    if (out) {
      const size_t fit = (m_data.size() - m_pos) / std::max<size_t>(e.min_binary_size(), 1);
      for (auto& c : out->columns) c.reserve(std::min<size_t>(fit, static_cast<size_t>(e.count)));
    }
    for (int64_t i = 0; i < e.count; ++i) {
      size_t column = 0;
      for (const Property& p : e.properties) {
        if (!p.is_list) {
          need(type_size(p.type), e, i);
          if (out)
            out->columns[column++].push_back(static_cast<float>(load_scalar(p.type, at(), m_swap)));
          m_pos += type_size(p.type);
          continue;
        }
        // A list: its length, then that many items, skipped.
        need(type_size(p.count_type), e, i);
        const double length = load_scalar(p.count_type, at(), m_swap);
        if (length < 0)
          throw InputError(m_file, format("{} {}: list '{}' has a negative length {}", e.name, i,
                                          p.name, length));
        m_pos += type_size(p.count_type);
        const size_t item = type_size(p.type);
        if (static_cast<size_t>(length) > (m_data.size() - m_pos) / item) ends_at(e, i);
        m_pos += static_cast<size_t>(length) * item;
      }
    }
  }

  /// InputError unless every byte was read.
  void expect_end(const Element* last) const {
    if (m_pos == m_data.size()) return;
    throw InputError(
        m_file,
        format("{} bytes follow the last element's data: the {} count ({}) does not "
               "fit the file size",
               m_data.size() - m_pos, last ? last->name : "element", last ? last->count : 0));
  }

 private:
  const char* at() const { return m_data.data() + m_pos; }
  void need(size_t n, const Element& e, int64_t i) const {
    if (m_data.size() - m_pos < n) ends_at(e, i);
  }
  [[noreturn]] void ends_at(const Element& e, int64_t i) const {
    throw InputError(m_file, format("truncated: the file ends at {} {} of {}", e.name, i, e.count));
  }

  /// Records of one size: checked against the bytes left at once, then decoded in blocks
  /// that stay in cache, one property at a time.
  void read_fixed(const Element& e, PlyVertices* out) {
    const size_t stride = e.min_binary_size();
    const size_t left = m_data.size() - m_pos;
    const uint64_t n = static_cast<uint64_t>(e.count);
    if (n > left / stride) ends_at(e, static_cast<int64_t>(left / stride));
    if (out) {
      std::vector<size_t> offsets;
      size_t offset = 0;
      for (const Property& p : e.properties) {
        offsets.push_back(offset);
        offset += type_size(p.type);
      }
      for (auto& c : out->columns) c.resize(n);
      constexpr size_t kBlock = 4096;  // records per block: ~1 MB for 3DGS's 248-byte records
      for (size_t b = 0; b < n; b += kBlock) {
        const size_t m = std::min<size_t>(kBlock, n - b);
        const char* base = at() + b * stride;
        for (size_t k = 0; k < e.properties.size(); ++k)
          decode_column(e.properties[k].type, base + offsets[k], stride, m, m_swap,
                        out->columns[k].data() + b);
      }
    }
    m_pos += n * stride;
  }

  std::string_view m_data;
  size_t m_pos;
  bool m_swap;
  const std::string& m_file;
};

// --- Ascii -----------------------------------------------------------------------------------

class AsciiBody {
 public:
  AsciiBody(std::string_view data, const Header& h, const std::string& file)
      : m_lines(data, h.body_offset, h.body_line),
        m_file(file),
        m_body_size(data.size() - h.body_offset) {}

  /// Reads (vertex: into `out`'s columns) or skips element `e`, one record per non-blank line.
  void read_element(const Element& e, PlyVertices* out) {
    if (e.properties.empty()) return;
    // Each value takes at least one byte: a count beyond that is not data that went missing
    // but a header that does not describe this file (and must not size the columns).
    const size_t max_records = m_body_size / e.properties.size();
    if (static_cast<uint64_t>(e.count) > max_records)
      throw InputError(m_file,
                       format("the {} count {} does not fit the file size ({} bytes after the "
                              "header hold at most {} records of {} values)",
                              e.name, e.count, m_body_size, max_records, e.properties.size()));
    if (out)
      for (auto& c : out->columns) c.resize(static_cast<size_t>(e.count));
    std::vector<std::string_view> t;
    for (int64_t i = 0; i < e.count; ++i) {
      if (!next_record(t))
        throw InputError(m_file,
                         format("truncated: the file ends at {} {} of {}", e.name, i, e.count));
      const SourceLocation where{m_file, m_lines.line()};
      size_t k = 0, column = 0;
      for (const Property& p : e.properties) {
        if (k >= t.size())
          throw InputError(where, format("{} {} has {} values: property '{}' is missing", e.name, i,
                                         t.size(), p.name));
        if (!p.is_list) {
          const double v = parse(t[k++], p.type, where, e, i, p.name);
          if (out) out->columns[column++][static_cast<size_t>(i)] = static_cast<float>(v);
          continue;
        }
        const double length = parse(t[k++], p.count_type, where, e, i, p.name);
        if (length < 0)
          throw InputError(where, format("{} {}: list '{}' has a negative length {}", e.name, i,
                                         p.name, length));
        if (length > static_cast<double>(t.size() - k))
          throw InputError(where, format("{} {}: list '{}' has length {} but {} values follow",
                                         e.name, i, p.name, length, t.size() - k));
        for (size_t j = 0; j < static_cast<size_t>(length); ++j)
          parse(t[k++], p.type, where, e, i, p.name);
      }
      if (k != t.size())
        throw InputError(
            where, format("{} {} has {} values, its properties take {}", e.name, i, t.size(), k));
    }
  }

  /// InputError if anything but blank lines follows the last element.
  void expect_end(const Element* last) {
    std::vector<std::string_view> t;
    if (next_record(t))
      throw InputError(
          SourceLocation{m_file, m_lines.line()},
          format("data after the last element: the {} count ({}) does not fit the file",
                 last ? last->name : "element", last ? last->count : 0));
  }

 private:
  bool next_record(std::vector<std::string_view>& t) {
    std::string_view line;
    while (m_lines.next(line)) {
      t = tokens_of(line);
      if (!t.empty()) return true;
    }
    return false;
  }

  /// One value of type `type`: an integer within the type's range, or a float ("nan" and
  /// "inf" included: the callers decide whether they are valid).
  double parse(std::string_view s, ScalarType type, const SourceLocation& where, const Element& e,
               int64_t i, const std::string& name) const {
    std::string_view d = s;
    if (d.size() > 1 && d[0] == '+' && d[1] != '-') d.remove_prefix(1);  // from_chars takes no '+'
    const char* end = d.data() + d.size();
    auto bad = [&](const char* what) {
      return InputError(where,
                        format("'{}' is not {} ({} {}, property '{}')", s, what, e.name, i, name));
    };
    if (is_integer(type)) {
      int64_t v = 0;
      const auto r = std::from_chars(d.data(), end, v);
      if (r.ec != std::errc() || r.ptr != end) throw bad("an integer");
      const int64_t lo = kTypeInfo[static_cast<int>(type)].lo,
                    hi = kTypeInfo[static_cast<int>(type)].hi;
      if (v < lo || v > hi)
        throw InputError(
            where, format("{} is out of the range of its type [{}, {}] ({} {}, property '{}')", v,
                          lo, hi, e.name, i, name));
      return static_cast<double>(v);
    }
    if (type == ScalarType::Float32) {
      // Parsed as float directly: through double, rounding twice can differ in the last bit.
      float v = 0;
      const auto r = std::from_chars(d.data(), end, v);
      if (r.ec == std::errc() && r.ptr == end) return v;
      if (r.ec != std::errc::result_out_of_range || r.ptr != end) throw bad("a number");
      // Beyond float's range: the double, rounded (to +-inf, or to 0 / a denormal).
    }
    double v = 0;
    const auto r = std::from_chars(d.data(), end, v);
    if (r.ec != std::errc() || r.ptr != end) throw bad("a number");
    return v;
  }

  LineReader m_lines;
  const std::string& m_file;
  size_t m_body_size;
};

/// The whole file in one read into a string of its size (core/base/fs.h's read_file goes
/// through a stringstream, which took seconds for a 250 MB splat file).
std::string read_whole_file(const fs::path& path) {
  require_file(path);
  std::ifstream in(path, std::ios::binary);
  if (!in)
    throw InputError(path.string(), std::string("cannot open file: ") + std::strerror(errno));
  std::error_code ec;
  const uintmax_t size = fs::file_size(path, ec);
  if (ec) throw InputError(path.string(), "cannot read the file size: " + ec.message());
  std::string data(static_cast<size_t>(size), '\0');
  in.read(data.data(), static_cast<std::streamsize>(size));
  if (static_cast<uintmax_t>(in.gcount()) != size) throw InputError(path.string(), "read error");
  return data;
}

}  // namespace

// --- PlyVertices -----------------------------------------------------------------------------

int PlyVertices::index(std::string_view name) const {
  for (size_t i = 0; i < names.size(); ++i)
    if (names[i] == name) return static_cast<int>(i);
  return -1;
}

bool PlyVertices::has(std::string_view name) const {
  return index(name) >= 0;
}

const std::vector<float>& PlyVertices::column(std::string_view name) const {
  const int i = index(name);
  if (i < 0) {
    std::string list;
    for (const std::string& n : names) list += (list.empty() ? "" : " ") + n;
    throw InputError(file, nrlab::format("the vertex element has no property '{}' (it has: {})",
                                         name, list.empty() ? "none" : list));
  }
  return columns[static_cast<size_t>(i)];
}

std::string PlyVertices::to_string() const {
  return nrlab::format("{} vertices, {} properties ({})", count, names.size(), format);
}

// --- Reading ---------------------------------------------------------------------------------

PlyVertices read_ply(const fs::path& path) {
  const std::string file = path.string();
  PlyVertices out;
  out.file = file;
  {
    const std::string data = read_whole_file(path);
    const Header h = parse_header(data, file);

    // The vertex element and its table.
    const Element* vertex = nullptr;
    std::string elements;
    for (const Element& e : h.elements) {
      elements += (elements.empty() ? "" : ", ") + e.name;
      if (e.name == "vertex") vertex = &e;
    }
    if (!vertex)
      throw InputError(
          file, format("no vertex element (elements: {})", elements.empty() ? "none" : elements));
    out.count = vertex->count;
    for (const Property& p : vertex->properties)
      if (!p.is_list) {
        out.names.push_back(p.name);
        out.types.push_back(p.type_name);
      }
    out.columns.resize(out.names.size());
    out.format = h.format;
    out.comments = h.comments;
    out.obj_info = h.obj_info;

    // The body: every element in order, the vertex one decoded, the others skipped.
    const Element* last = h.elements.empty() ? nullptr : &h.elements.back();
    if (h.encoding == Encoding::Ascii) {
      AsciiBody body(data, h, file);
      for (const Element& e : h.elements) body.read_element(e, &e == vertex ? &out : nullptr);
      body.expect_end(last);
    } else {
      const bool swap =
          (h.encoding == Encoding::BigEndian) != (std::endian::native == std::endian::big);
      BinaryBody body(data, h.body_offset, swap, file);
      for (const Element& e : h.elements) body.read_element(e, &e == vertex ? &out : nullptr);
      body.expect_end(last);
    }
  }  // the file's bytes are freed here, before the caller converts the table
  return out;
}

// --- Writing ---------------------------------------------------------------------------------

void write_ply(const fs::path& path, const std::vector<std::string>& names,
               const std::vector<std::vector<float>>& columns,
               const std::vector<std::string>& comments) {
  NR_CHECK(names.size(), ==, columns.size());
  const size_t n = columns.empty() ? 0 : columns[0].size();
  for (size_t i = 0; i < names.size(); ++i) {
    NR_CHECK(columns[i].size(), ==, n);
    NR_CHECK_MSG(!names[i].empty() && names[i].find_first_of(" \t\r\n") == std::string::npos,
                 "PLY property name '{}' is empty or has whitespace", names[i]);
    NR_CHECK_MSG(std::find(names.begin(), names.begin() + static_cast<std::ptrdiff_t>(i),
                           names[i]) == names.begin() + static_cast<std::ptrdiff_t>(i),
                 "PLY property name '{}' appears twice", names[i]);
  }

  // The header.
  std::string out = "ply\nformat binary_little_endian 1.0\n";
  for (const std::string& c : comments) {
    NR_CHECK_MSG(c.find_first_of("\r\n") == std::string::npos, "PLY comment '{}' has a line break",
                 c);
    out += "comment " + c + "\n";
  }
  out += format("element vertex {}\n", n);
  for (const std::string& name : names) out += "property float " + name + "\n";
  out += "end_header\n";

  // The records: every vertex's values in property order, little-endian float32.
  const size_t header = out.size();
  out.resize(header + n * names.size() * sizeof(float));
  char* p = out.data() + header;
  for (size_t i = 0; i < n; ++i)
    for (const std::vector<float>& c : columns) {
      uint32_t u = std::bit_cast<uint32_t>(c[i]);
      if constexpr (std::endian::native == std::endian::big) u = __builtin_bswap32(u);
      std::memcpy(p, &u, sizeof(u));
      p += sizeof(u);
    }
  write_file_atomic(path, out);
}

}  // namespace nrlab::datasets
