// Internal pieces of the OBJ loader shared by obj_loader.cpp and obj_mtl.cpp. Not part of
// nrlab's interface.
#pragma once

#include <map>
#include <string>
#include <string_view>
#include <vector>

#include "core/base/error.h"
#include "core/base/fs.h"
#include "core/scene/scene.h"

namespace nrlab::obj {

/// The whitespace-separated tokens of `line` (views into it).
std::vector<std::string_view> tokenize(std::string_view line);

/// Calls body(line, tokens, line_number) for every line of `text` that has tokens once its
/// comment ('#' to the end of the line) is removed; line numbers are 1-based.
template <class Body>
void for_each_statement(std::string_view text, Body&& body) {
  size_t pos = 0;
  int line_no = 0;
  while (pos < text.size()) {
    size_t eol = text.find('\n', pos);
    if (eol == std::string_view::npos) eol = text.size();
    std::string_view line = text.substr(pos, eol - pos);
    pos = eol + 1;
    ++line_no;
    if (size_t hash = line.find('#'); hash != std::string_view::npos) line = line.substr(0, hash);
    const auto tokens = tokenize(line);
    if (!tokens.empty()) body(line, tokens, line_no);
  }
}

/// `s` as a float; InputError at `where` naming the token when it is not a finite number.
float parse_float(std::string_view s, const SourceLocation& where);

/// `s` as an integer; InputError at `where` when it is not one.
long parse_int(std::string_view s, const SourceLocation& where);

/// One MTL material: the converted Material (texture references unset) and its map_Kd.
struct MtlMaterial {
  Material material;
  fs::path map_kd;              ///< diffuse texture file, empty when none
  SourceLocation map_kd_where;  ///< where map_Kd was given, for errors
};

/// Parses MTL `file` into `out` (a later newmtl of the same name replaces the earlier one).
/// `where` is the mtllib statement, for the error when the file is missing.
void read_mtl(const fs::path& file, const SourceLocation& where,
              std::map<std::string, MtlMaterial>& out);

/// Loads an image file as a Texture of linear values: integer (8/16-bit) colour channels are
/// sRGB-decoded when `srgb`, float formats are taken as linear; alpha stays linear. Grey becomes
/// RGB and grey-alpha RGBA. InputError at `where` when the file is missing or unreadable.
Texture load_texture_file(const fs::path& file, bool srgb, const SourceLocation& where);

}  // namespace nrlab::obj
