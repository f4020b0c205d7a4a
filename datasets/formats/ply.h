// PLY files (Greg Turk's polygon file format, as Paul Bourke's description and the `plyfile`
// Python package read and write it): the `vertex` element of a file in any of the three
// formats, as a table of float32 columns, and a writer of such tables. Point clouds and 3D
// Gaussian splatting models (neural/gaussians/gaussian_ply.h) are stored this way.
//
// What the reader accepts:
//  - `format ascii 1.0`, `binary_little_endian 1.0`, `binary_big_endian 1.0`;
//  - scalar types char uchar short ushort int uint float double and their sized aliases
//    int8 uint8 int16 uint16 int32 uint32 float32 float64;
//  - `comment` and `obj_info` lines anywhere in the header; lines ending in \n or \r\n;
//  - any other elements (faces, edges, ...) before or after `vertex`, list properties included:
//    they are skipped, in every format;
//  - list properties of the vertex element itself are skipped too (not columns).
// Every value is stored as float32: uchar colours keep their values 0..255, integers beyond
// 2^24 and doubles lose precision (a georeferenced cloud should be shifted before export).
// Ascii files hold one element record per line (blank lines are skipped).
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

namespace nrlab::datasets {

/// The vertex element of a PLY file: `count` rows, one float32 column per scalar property.
struct PlyVertices {
  std::string file;                         ///< the file read (for error messages)
  int64_t count = 0;                        ///< number of vertices
  std::vector<std::string> names;           ///< scalar property names, in file order
  std::vector<std::string> types;           ///< their types as the header spells them ("uchar")
  std::vector<std::vector<float>> columns;  ///< per name, `count` values
  std::string format;                 ///< "ascii", "binary_little_endian", "binary_big_endian"
  std::vector<std::string> comments;  ///< text of the `comment` lines, in order
  std::vector<std::string> obj_info;  ///< text of the `obj_info` lines, in order

  /// Whether the vertex element has a scalar property `name`.
  bool has(std::string_view name) const;
  /// The index of property `name` in `names`, or -1.
  int index(std::string_view name) const;
  /// The column of property `name`; InputError naming the file and listing the properties
  /// when there is none.
  const std::vector<float>& column(std::string_view name) const;
  /// "N vertices, P properties (format)".
  std::string to_string() const;
};

/// Reads the vertex element of a PLY file. InputError naming the file (and the header or ascii
/// line where there is one) for: a file that does not start with `ply`, a header without
/// `end_header`, an unknown format, version, type or header keyword, a property outside an
/// element, a duplicate vertex property, no vertex element, a truncated body ("the file ends
/// at vertex 12 of 100"), a malformed ascii number or an ascii record with too few or too many
/// values, an integer out of its type's range, a negative list length, and a vertex count that
/// does not fit the file size (more data than the header declares, or an ascii count that
/// the file could not hold).
PlyVertices read_ply(const std::filesystem::path& path);

/// Writes a vertex-only PLY file in binary_little_endian with float32 properties `names`
/// (`columns[i]` holds property i of every vertex; all the same length) and one `comment` line
/// per entry of `comments`, through a temporary name renamed over `path`. Names must be
/// non-empty, unique and free of whitespace, comments free of line breaks (InternalError).
void write_ply(const std::filesystem::path& path, const std::vector<std::string>& names,
               const std::vector<std::vector<float>>& columns,
               const std::vector<std::string>& comments = {});

}  // namespace nrlab::datasets
