// nrlab-test-labels: unit
// PLY: the writer's output read back bit for bit; one table with every scalar type written by
// this test (not by the writer) in ascii, binary little and big endian, between elements with
// list properties that must be skipped, read to the same values; and every kind of bad file,
// each message checked for the file's name and the problem.
#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>

#include "core/base/error.h"
#include "core/base/format.h"
#include "core/base/fs.h"
#include "datasets/formats/ply.h"
#include "tests/testing/testing.h"

namespace nrlab::datasets {
namespace {

namespace fs = std::filesystem;

enum class Enc { Ascii, Little, Big };

const char* format_line(Enc e) {
  return e == Enc::Ascii    ? "format ascii 1.0\n"
         : e == Enc::Little ? "format binary_little_endian 1.0\n"
                            : "format binary_big_endian 1.0\n";
}

/// Appends `v` as PLY type `type` in encoding `e` (ascii: the value and a space).
void put(std::string& out, const std::string& type, double v, Enc e) {
  if (e == Enc::Ascii) {
    char buf[64];
    if (type == "float" || type == "float32")
      std::snprintf(buf, sizeof(buf), "%.9g ", static_cast<double>(static_cast<float>(v)));
    else if (type == "double" || type == "float64")
      std::snprintf(buf, sizeof(buf), "%.17g ", v);
    else
      std::snprintf(buf, sizeof(buf), "%lld ", static_cast<long long>(v));
    out += buf;
    return;
  }
  unsigned char b[8];
  size_t n = 0;
  auto raw = [&](auto x) {
    n = sizeof(x);
    std::memcpy(b, &x, n);
  };
  if (type == "char" || type == "int8")
    raw(static_cast<int8_t>(v));
  else if (type == "uchar" || type == "uint8")
    raw(static_cast<uint8_t>(v));
  else if (type == "short" || type == "int16")
    raw(static_cast<int16_t>(v));
  else if (type == "ushort" || type == "uint16")
    raw(static_cast<uint16_t>(v));
  else if (type == "int" || type == "int32")
    raw(static_cast<int32_t>(v));
  else if (type == "uint" || type == "uint32")
    raw(static_cast<uint32_t>(v));
  else if (type == "float" || type == "float32")
    raw(static_cast<float>(v));
  else
    raw(v);
  // This test runs on little-endian machines; big endian reverses the bytes.
  static_assert(std::endian::native == std::endian::little);
  if (e == Enc::Big) std::reverse(b, b + n);
  out.append(reinterpret_cast<const char*>(b), n);
}

void end_record(std::string& out, Enc e) {
  if (e == Enc::Ascii) out += "\n";
}

struct Column {
  std::string name, type;
  std::vector<double> values;  // per vertex
};

/// Every scalar type and alias, with extreme values.
std::vector<Column> table() {
  return {
      {"a", "char", {-128, 127, 0}},
      {"b", "uchar", {0, 255, 128}},
      {"c", "short", {-32768, 32767, -1}},
      {"d", "ushort", {0, 65535, 300}},
      {"e", "int", {-2147483648.0, 2147483647.0, 16777217}},
      {"f", "uint", {0, 4294967295.0, 7}},
      {"g", "float", {0.1, -3.5e38, 1.17549435e-38}},
      {"h", "double", {0.1, 1e300, -2.5}},
      {"i", "int8", {-5, 5, 0}},
      {"j", "uint8", {1, 2, 3}},
      {"k", "int16", {-300, 300, 0}},
      {"l", "uint16", {4, 5, 6}},
      {"m", "int32", {-7, 7, 0}},
      {"n", "uint32", {8, 9, 10}},
      {"o", "float32", {1.5, -0.0, 123456.789}},
      {"p", "float64", {-1e-3, 2, 1e-310}},
  };
}

/// A file with a face element (lists) before the vertices, a list property among the
/// vertices' and two elements after them, one with a list: all skipped by the reader.
std::string table_file(Enc e, bool crlf = false) {
  const std::vector<Column> cols = table();
  std::string h = std::string("ply\n") + format_line(e) + "comment made by test_ply\n" +
                  "obj_info generic table\n";
  h += "element face 3\nproperty list uchar int vertex_indices\nproperty uchar flags\n";
  h += "element vertex 3\n";
  for (size_t i = 0; i < cols.size(); ++i) {
    h += "property " + cols[i].type + " " + cols[i].name + "\n";
    if (i == 7) h += "property list ushort double samples\n";
  }
  h += "element edge 2\nproperty int vertex1\nproperty int vertex2\n";
  h += "element strip 1\nproperty list uint int indices\n";
  h += "end_header\n";
  if (crlf) {
    std::string t;
    for (char c : h) t += c == '\n' ? std::string("\r\n") : std::string(1, c);
    h = t;
  }
  std::string body;
  const std::vector<std::vector<int>> faces = {{0, 1, 2}, {0, 2, 1, 0}, {}};
  for (const auto& f : faces) {
    put(body, "uchar", static_cast<double>(f.size()), e);
    for (int v : f) put(body, "int", v, e);
    put(body, "uchar", 9, e);
    end_record(body, e);
  }
  for (size_t r = 0; r < 3; ++r) {
    for (size_t i = 0; i < cols.size(); ++i) {
      put(body, cols[i].type, cols[i].values[r], e);
      if (i == 7) {
        put(body, "ushort", static_cast<double>(r), e);
        for (size_t k = 0; k < r; ++k) put(body, "double", 0.5 * static_cast<double>(k), e);
      }
    }
    end_record(body, e);
  }
  for (int r = 0; r < 2; ++r) {
    put(body, "int", r, e);
    put(body, "int", r + 1, e);
    end_record(body, e);
  }
  put(body, "uint", 5, e);
  for (int v = 0; v < 5; ++v) put(body, "int", v, e);
  end_record(body, e);
  return h + body;
}

void expect_table(const PlyVertices& v) {
  const std::vector<Column> cols = table();
  EXPECT_EQ(v.count, 3);
  ASSERT_EQ(v.names.size(), cols.size());  // the vertex list property is no column
  ASSERT_EQ(v.columns.size(), cols.size());
  for (size_t i = 0; i < cols.size(); ++i) {
    EXPECT_EQ(v.names[i], cols[i].name);
    EXPECT_EQ(v.types[i], cols[i].type);
    ASSERT_EQ(v.columns[i].size(), 3u);
    for (size_t r = 0; r < 3; ++r)
      EXPECT_EQ(std::bit_cast<uint32_t>(v.columns[i][r]),
                std::bit_cast<uint32_t>(static_cast<float>(cols[i].values[r])))
          << cols[i].name << "[" << r << "] = " << v.columns[i][r] << " in " << v.format;
  }
  EXPECT_EQ(v.comments, std::vector<std::string>{"made by test_ply"});
  EXPECT_EQ(v.obj_info, std::vector<std::string>{"generic table"});
}

TEST(Ply, EveryTypeReadsTheSameInAllThreeFormats) {
  testing::ScratchDir dir;
  const struct {
    Enc enc;
    const char* file;
    const char* format;
  } cases[] = {{Enc::Ascii, "a.ply", "ascii"},
               {Enc::Little, "le.ply", "binary_little_endian"},
               {Enc::Big, "be.ply", "binary_big_endian"}};
  for (const auto& c : cases) {
    SCOPED_TRACE(c.format);
    const PlyVertices v = read_ply(dir.write(c.file, table_file(c.enc)));
    EXPECT_EQ(v.format, c.format);
    expect_table(v);
    EXPECT_EQ(v.to_string(), format("3 vertices, 16 properties ({})", c.format));
  }
}

TEST(Ply, HeaderLinesMayEndInCrLf) {
  testing::ScratchDir dir;
  expect_table(read_ply(dir.write("le.ply", table_file(Enc::Little, true))));
  expect_table(read_ply(dir.write("a.ply", table_file(Enc::Ascii, true))));
}

TEST(Ply, UcharColoursKeepTheirValues) {
  testing::ScratchDir dir;
  const PlyVertices v = read_ply(dir.write(
      "c.ply",
      "ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty uchar red\n"
      "property uchar green\nproperty uchar blue\nend_header\n0.5 255 0 17\n\n-1 1 254 128\n"));
  EXPECT_EQ(v.column("red"), (std::vector<float>{255, 1}));
  EXPECT_EQ(v.column("green"), (std::vector<float>{0, 254}));
  EXPECT_EQ(v.column("blue"), (std::vector<float>{17, 128}));
  EXPECT_EQ(v.column("x"), (std::vector<float>{0.5f, -1}));
  EXPECT_TRUE(v.has("red"));
  EXPECT_FALSE(v.has("alpha"));
  EXPECT_EQ(v.index("blue"), 3);
  NR_EXPECT_THROW_MSG(v.column("alpha"), InputError,
                      "no property 'alpha' (it has: x red green blue)");
}

TEST(Ply, WriterRoundTripsBitExact) {
  testing::ScratchDir dir;
  const float denormal = std::bit_cast<float>(uint32_t{1});
  const float nan = std::bit_cast<float>(uint32_t{0x7fc01234});
  const std::vector<std::string> names = {"x", "y", "f_rest_0"};
  const std::vector<std::vector<float>> cols = {
      {0.1f, -0.0f, denormal, 3.4e38f}, {1, 2, 3, 4}, {nan, -1e-7f, 0, 1.0f / 3}};
  const fs::path p = dir / "sub/out.ply";
  write_ply(p, names, cols, {"hello", "second comment"});
  const std::string bytes = read_file(p);
  const std::string header =
      "ply\nformat binary_little_endian 1.0\ncomment hello\ncomment second comment\n"
      "element vertex 4\nproperty float x\nproperty float y\nproperty float f_rest_0\nend_header\n";
  ASSERT_EQ(bytes.substr(0, header.size()), header);
  EXPECT_EQ(bytes.size(), header.size() + 4 * 3 * 4);
  // Records interleave the columns: vertex 1's y is the 5th float.
  float y1 = 0;
  std::memcpy(&y1, bytes.data() + header.size() + 4 * 4, 4);
  EXPECT_EQ(y1, 2.0f);

  const PlyVertices v = read_ply(p);
  EXPECT_EQ(v.format, "binary_little_endian");
  EXPECT_EQ(v.names, names);
  EXPECT_EQ(v.types, (std::vector<std::string>{"float", "float", "float"}));
  EXPECT_EQ(v.comments, (std::vector<std::string>{"hello", "second comment"}));
  ASSERT_EQ(v.columns.size(), 3u);
  for (size_t c = 0; c < 3; ++c)
    for (size_t i = 0; i < 4; ++i)
      EXPECT_EQ(std::bit_cast<uint32_t>(v.columns[c][i]), std::bit_cast<uint32_t>(cols[c][i]));
  // No temporary file is left next to it.
  size_t n_files = 0;
  for (const auto& entry : fs::directory_iterator(dir / "sub")) n_files += entry.is_regular_file();
  EXPECT_EQ(n_files, 1u);
}

TEST(Ply, EmptyTableAndZeroVertices) {
  testing::ScratchDir dir;
  write_ply(dir / "empty.ply", {"x"}, {{}});
  const PlyVertices v = read_ply(dir / "empty.ply");
  EXPECT_EQ(v.count, 0);
  EXPECT_EQ(v.names, std::vector<std::string>{"x"});
  EXPECT_TRUE(v.columns[0].empty());
}

TEST(Ply, WriterRejectsBadNamesAsInvariants) {
  testing::ScratchDir dir;
  EXPECT_THROW(write_ply(dir / "a.ply", {"x", "x"}, {{1}, {2}}), InternalError);
  EXPECT_THROW(write_ply(dir / "a.ply", {"x y"}, {{1}}), InternalError);
  EXPECT_THROW(write_ply(dir / "a.ply", {"x", "y"}, {{1}, {2, 3}}), InternalError);
  EXPECT_THROW(write_ply(dir / "a.ply", {"x"}, {{1}}, {"two\nlines"}), InternalError);
  EXPECT_FALSE(fs::exists(dir / "a.ply"));
}

// --- Errors --------------------------------------------------------------------------------

/// EXPECTs read_ply(file) to throw InputError naming the file and containing `detail`.
void expect_error(const fs::path& file, const std::string& detail) {
  try {
    read_ply(file);
    ADD_FAILURE() << "expected InputError containing \"" << detail << "\" for " << file;
  } catch (const InputError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find(file.string()), std::string::npos) << m;
    EXPECT_NE(m.find(detail), std::string::npos) << m;
  }
}

std::string floats_le(size_t n) {
  std::string s;
  for (size_t i = 0; i < n; ++i) put(s, "float", static_cast<double>(i), Enc::Little);
  return s;
}

const char* kXyz = "property float x\nproperty float y\nproperty float z\n";

TEST(Ply, HeaderErrors) {
  testing::ScratchDir d;
  expect_error(d / "missing.ply", "not found");
  expect_error(d.write("empty.ply", ""), "not a PLY file");
  expect_error(d.write("obj.ply", "v 1 2 3\n"), "not a PLY file");
  expect_error(d.write("noend.ply", "ply\nformat ascii 1.0\nelement vertex 1\n"), "no end_header");
  expect_error(d.write("fmt.ply", "ply\nformat binary_middle_endian 1.0\nend_header\n"),
               "fmt.ply:2: unknown format 'binary_middle_endian'");
  expect_error(d.write("ver.ply", "ply\nformat ascii 2.0\nend_header\n"),
               "ver.ply:2: format version '2.0'");
  expect_error(d.write("nofmt.ply", "ply\nelement vertex 0\nend_header\n"), "no format line");
  expect_error(
      d.write("type.ply",
              "ply\nformat ascii 1.0\nelement vertex 1\nproperty float128 x\nend_header\n"),
      "type.ply:4: unknown property type 'float128' (PLY has char, uchar");
  expect_error(
      d.write("lcount.ply",
              "ply\nformat ascii 1.0\nelement face 1\nproperty list float int v\nend_header\n"),
      "list length type 'float' is not an integer type");
  expect_error(d.write("orphan.ply", "ply\nformat ascii 1.0\nproperty float x\nend_header\n"),
               "orphan.ply:3: a property before any element");
  expect_error(d.write("kw.ply", "ply\nformat ascii 1.0\nelemnt vertex 1\nend_header\n"),
               "kw.ply:3: unknown header keyword 'elemnt'");
  expect_error(d.write("count.ply", "ply\nformat ascii 1.0\nelement vertex -4\nend_header\n"),
               "count.ply:3: expected 'element <name> <count>'");
  expect_error(d.write("dup.ply",
                       "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\n"
                       "property double x\nend_header\n1 2\n"),
               "dup.ply:5: element 'vertex' has a second property 'x'");
  expect_error(d.write("novert.ply",
                       "ply\nformat ascii 1.0\nelement face 0\n"
                       "property list uchar int vertex_indices\nend_header\n"),
               "no vertex element (elements: face)");
}

TEST(Ply, TruncatedFiles) {
  testing::ScratchDir d;
  const std::string h = std::string("ply\nformat binary_little_endian 1.0\nelement vertex 100\n") +
                        kXyz + "end_header\n";
  // 12 whole vertices and half of the 13th.
  expect_error(d.write("le.ply", h + floats_le(12 * 3 + 1) + "xx"),
               "truncated: the file ends at vertex 12 of 100");
  const std::string hb = std::string("ply\nformat binary_big_endian 1.0\nelement vertex 100\n") +
                         kXyz + "end_header\n";
  expect_error(d.write("be.ply", hb), "the file ends at vertex 0 of 100");
  // A huge count is caught before anything is allocated.
  const std::string huge =
      std::string("ply\nformat binary_little_endian 1.0\nelement vertex 1000000000000000\n") +
      kXyz + "end_header\n";
  expect_error(d.write("huge.ply", huge + floats_le(30)),
               "the file ends at vertex 10 of 1000000000000000");
  // Inside a list of an element before the vertices.
  std::string face =
      "ply\nformat binary_little_endian 1.0\nelement face 2\nproperty list uchar int "
      "vertex_indices\n"
      "element vertex 1\nproperty float x\nend_header\n";
  put(face, "uchar", 3, Enc::Little);
  for (int i = 0; i < 3; ++i) put(face, "int", i, Enc::Little);
  put(face, "uchar", 200, Enc::Little);
  put(face, "int", 1, Enc::Little);
  expect_error(d.write("face.ply", face), "the file ends at face 1 of 2");
  // Ascii: 12 of 20 vertex lines.
  std::string a = std::string("ply\nformat ascii 1.0\nelement vertex 20\n") + kXyz + "end_header\n";
  for (int i = 0; i < 12; ++i) a += "1.5 2.5 3.5\n";
  expect_error(d.write("a.ply", a), "truncated: the file ends at vertex 12 of 20");
}

TEST(Ply, CountsThatDoNotFitTheFileSize) {
  testing::ScratchDir d;
  const std::string h = std::string("ply\nformat binary_little_endian 1.0\nelement vertex 2\n") +
                        kXyz + "end_header\n";
  expect_error(d.write("long.ply", h + floats_le(9)),
               "12 bytes follow the last element's data: the vertex "
               "count (2) does not fit the file size");
  std::string a =
      std::string("ply\nformat ascii 1.0\nelement vertex 1000000000\n") + kXyz + "end_header\n";
  expect_error(d.write("a.ply", a + "1 2 3\n"),
               "the vertex count 1000000000 does not fit the file size");
  std::string extra =
      std::string("ply\nformat ascii 1.0\nelement vertex 1\n") + kXyz + "end_header\n";
  expect_error(
      d.write("extra.ply", extra + "1 2 3\n4 5 6\n\n"),
      "extra.ply:9: data after the last element: the vertex count (1) does not fit the file");
}

TEST(Ply, MalformedAsciiRecords) {
  testing::ScratchDir d;
  const std::string h =
      std::string("ply\nformat ascii 1.0\nelement vertex 3\n") + kXyz + "end_header\n";
  // The header takes 7 lines: line 8 is vertex 0, line 9 vertex 1.
  expect_error(d.write("nan.ply", h + "1 2 3\n1.0 abc 3\n1 2 3\n"),
               "nan.ply:9: 'abc' is not a number (vertex 1, property 'y')");
  expect_error(d.write("comma.ply", h + "1 2 3\n1 2 3\n1,5 2 3\n"),
               "comma.ply:10: '1,5' is not a number");
  expect_error(d.write("few.ply", h + "1 2 3\n1 2\n1 2 3\n"),
               "few.ply:9: vertex 1 has 2 values: property 'z' is missing");
  expect_error(d.write("many.ply", h + "1 2 3 4\n1 2 3\n1 2 3\n"),
               "many.ply:8: vertex 0 has 4 values, its properties take 3");
  const std::string hc =
      "ply\nformat ascii 1.0\nelement vertex 1\nproperty uchar red\nproperty int i\nend_header\n";
  expect_error(d.write("range.ply", hc + "256 0\n"),
               "range.ply:7: 256 is out of the range of its type [0, 255]");
  expect_error(d.write("int.ply", hc + "1 2.5\n"),
               "'2.5' is not an integer (vertex 0, property 'i')");
  const std::string hl =
      "ply\nformat ascii 1.0\nelement face 1\nproperty list uchar int v\nelement vertex 0\n"
      "end_header\n";
  expect_error(d.write("list.ply", hl + "4 1 2 3\n"),
               "list.ply:7: face 0: list 'v' has length 4 but 3 values follow");
  // Accepted spellings: a leading '+', exponents, nan and inf (callers judge those).
  const PlyVertices v = read_ply(d.write("ok.ply", h + "+1 -2e1 3E-1\nnan inf -inf\n1e0 .5 -0\n"));
  EXPECT_EQ(v.column("x")[0], 1.0f);
  EXPECT_EQ(v.column("y")[0], -20.0f);
  EXPECT_EQ(v.column("z")[0], 0.3f);
  EXPECT_TRUE(std::isnan(v.column("x")[1]));
  EXPECT_EQ(v.column("z")[1], -std::numeric_limits<float>::infinity());
  EXPECT_EQ(v.column("y")[2], 0.5f);
  EXPECT_TRUE(std::signbit(v.column("z")[2]));
  NR_EXPECT_THROW_MSG(read_ply(d.write("hex.ply", h + "0x1 1 1\n1 1 1\n1 1 1\n")), InputError,
                      "'0x1' is not a number");
}

TEST(Ply, NegativeBinaryListLength) {
  testing::ScratchDir d;
  std::string s =
      "ply\nformat binary_big_endian 1.0\nelement face 1\nproperty list char int v\n"
      "element vertex 0\nend_header\n";
  put(s, "char", -1, Enc::Big);
  expect_error(d.write("neg.ply", s), "face 0: list 'v' has a negative length -1");
}

}  // namespace
}  // namespace nrlab::datasets
