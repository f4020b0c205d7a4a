// Internal pieces of the glTF loader shared by its translation units (gltf_loader.cpp,
// gltf_accessor.cpp, gltf_mesh.cpp, gltf_material.cpp). Not part of nrlab's interface: only
// these files include <tiny_gltf.h>.
#pragma once

#include <map>
#include <memory>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include <tiny_gltf.h>

#include "core/base/error.h"
#include "core/base/format.h"
#include "core/scene/gltf_loader.h"

namespace nrlab::gltf {

/// State of one append_gltf call: the parsed file, the scene being filled and caches that map
/// glTF objects to what was appended for them.
struct Context {
  const tinygltf::Model& model;
  std::string file;  ///< the file as given, for messages
  const GltfOptions& options;
  Scene& scene;
  std::string tinygltf_warnings;  ///< tinygltf's own warnings (quoted when an image is missing)

  std::map<int, int> materials;                  ///< glTF material -> scene material
  int default_material = -1;                     ///< scene index of the grey default, once made
  std::map<std::pair<int, bool>, int> textures;  ///< (glTF texture, sRGB) -> scene texture
  std::map<std::pair<int, bool>, std::shared_ptr<const Image>> images;  ///< (glTF image, sRGB)
  std::set<std::string> warned;  ///< keys of warnings already logged once

  /// Throws InputError naming the file.
  [[noreturn]] void fail(const std::string& message) const { throw InputError(file, message); }
  /// Logs "<file>: <message>" as a warning the first time `key` is seen.
  void warn_once(const std::string& key, const std::string& message);
  /// Throws unless 0 <= index < size; `what` names the reference ("node 3: mesh").
  void check_index(int index, size_t size, const std::string& what) const;
};

// --- Accessors (gltf_accessor.cpp) ---------------------------------------------------------------

/// The elements of accessor `index` as floats, `n_components` per element (the accessor's type
/// must have exactly that many). Integer components are converted with glTF's normalization
/// rules when the accessor is normalized, and by value otherwise (KHR_mesh_quantization).
/// Handles byteStride, accessors without a bufferView (zeros) and sparse accessors. `what` names
/// the use in messages ("mesh 'Cube' POSITION"). Throws InputError on any inconsistency.
std::vector<float> read_floats(Context& ctx, int index, int n_components, const std::string& what);

/// The elements of scalar index accessor `index` (unsigned byte, short or int components).
std::vector<uint32_t> read_indices(Context& ctx, int index, const std::string& what);

// --- Materials and textures (gltf_material.cpp) --------------------------------------------------

/// Scene index of glTF material `gltf_material`, converted on first use; -1 gives the grey
/// default material (created once per file).
int material_index(Context& ctx, int gltf_material);

// --- Meshes (gltf_mesh.cpp) ----------------------------------------------------------------------

/// Converts every triangle primitive of glTF mesh `gltf_mesh` to a Mesh appended to the scene
/// and returns their scene indices (empty when no primitive has triangles).
std::vector<int> convert_mesh(Context& ctx, int gltf_mesh);

/// "kind index ('name')", or "kind index" for an unnamed object, for messages.
inline std::string describe(const char* kind, int index, const std::string& name) {
  return name.empty() ? format("{} {}", kind, index) : format("{} {} ('{}')", kind, index, name);
}

// --- Small helpers on tinygltf's JSON values (gltf_material.cpp) ---------------------------------

/// Member `key` of a JSON object value, or nullptr when absent or `v` is not an object.
const tinygltf::Value* member(const tinygltf::Value& v, const std::string& key);
/// Member `key` as a number, or `fallback` when absent; InputError when it is not a number.
double number_or(const Context& ctx, const tinygltf::Value& v, const std::string& key,
                 double fallback, const std::string& what);

}  // namespace nrlab::gltf
