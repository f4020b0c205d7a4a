// glTF mesh primitives to nrlab Meshes: attributes, topology conversion, clean-up.
#include <cmath>

#include "core/base/log.h"
#include "core/scene/gltf_internal.h"
#include "core/scene/mesh_util.h"

namespace nrlab::gltf {

namespace {

/// Triangles of one primitive from its (possibly implicit) index list and topology `mode`.
std::vector<Vec3u> triangulate(Context& ctx, const std::vector<uint32_t>& idx, int mode,
                               const std::string& what) {
  std::vector<Vec3u> tris;
  const size_t n = idx.size();
  if (mode == TINYGLTF_MODE_TRIANGLES) {
    if (n % 3 != 0)
      ctx.fail(format("{}: {} indices is not a multiple of 3 for TRIANGLES", what, n));
    tris.reserve(n / 3);
    for (size_t i = 0; i + 2 < n; i += 3) tris.push_back({idx[i], idx[i + 1], idx[i + 2]});
  } else if (mode == TINYGLTF_MODE_TRIANGLE_STRIP) {
    // glTF 3.7.2.1: triangle i is (v_i, v_{i+1+i%2}, v_{i+2-i%2}), which keeps the winding.
    for (size_t i = 0; i + 2 < n; ++i)
      tris.push_back(i % 2 == 0 ? Vec3u{idx[i], idx[i + 1], idx[i + 2]}
                                : Vec3u{idx[i], idx[i + 2], idx[i + 1]});
  } else if (mode == TINYGLTF_MODE_TRIANGLE_FAN) {
    // Triangle i is (v_{i+1}, v_{i+2}, v_0).
    for (size_t i = 0; i + 2 < n; ++i) tris.push_back({idx[i + 1], idx[i + 2], idx[0]});
  }
  return tris;
}

std::vector<Vec3f> to_vec3(const std::vector<float>& v) {
  std::vector<Vec3f> out(v.size() / 3);
  for (size_t i = 0; i < out.size(); ++i) out[i] = {v[3 * i], v[3 * i + 1], v[3 * i + 2]};
  return out;
}

std::vector<Vec2f> to_vec2(const std::vector<float>& v) {
  std::vector<Vec2f> out(v.size() / 2);
  for (size_t i = 0; i < out.size(); ++i) out[i] = {v[2 * i], v[2 * i + 1]};
  return out;
}

/// True when the scene material uses the second UV set.
bool uses_uv_set_1(const Material& m) {
  for (const TextureRef* r : {&m.base_color_texture, &m.roughness_texture, &m.metallic_texture,
                              &m.transmission_texture, &m.emission_texture, &m.normal_texture})
    if (r->valid() && r->uv_set == 1) return true;
  return false;
}

/// Converts primitive `p` of glTF mesh `mesh_index`; false when it has no triangles.
bool convert_primitive(Context& ctx, int mesh_index, size_t p, Mesh* out) {
  const tinygltf::Mesh& gm = ctx.model.meshes[static_cast<size_t>(mesh_index)];
  const tinygltf::Primitive& prim = gm.primitives[p];
  const std::string mesh_name = gm.name.empty() ? format("mesh{}", mesh_index) : gm.name;
  const std::string what = format("{} primitive {}", describe("mesh", mesh_index, gm.name), p);

  // Topology: triangles, strips and fans; points and lines have no area to render.
  const int mode = prim.mode < 0 ? TINYGLTF_MODE_TRIANGLES : prim.mode;
  if (mode == TINYGLTF_MODE_POINTS || mode == TINYGLTF_MODE_LINE ||
      mode == TINYGLTF_MODE_LINE_LOOP || mode == TINYGLTF_MODE_LINE_STRIP) {
    ctx.warn_once(
        format("mode:{}", mesh_index),
        format("mesh '{}' has point or line primitives (mode {}); skipped", mesh_name, mode));
    return false;
  }
  if (mode != TINYGLTF_MODE_TRIANGLES && mode != TINYGLTF_MODE_TRIANGLE_STRIP &&
      mode != TINYGLTF_MODE_TRIANGLE_FAN)
    ctx.fail(format("{}: invalid primitive mode {}", what, mode));

  // Material first: it decides whether TEXCOORD_1 is needed.
  if (prim.material >= 0)
    ctx.check_index(prim.material, ctx.model.materials.size(), what + ": material");
  out->material = material_index(ctx, prim.material);
  out->name = gm.primitives.size() > 1 ? format("{}/{}", mesh_name, p) : mesh_name;

  // Attributes.
  auto attribute = [&](const char* key) {
    auto it = prim.attributes.find(key);
    return it == prim.attributes.end() ? -1 : it->second;
  };
  const int position = attribute("POSITION");
  if (position < 0) ctx.fail(format("{}: has no POSITION attribute", what));
  out->positions = to_vec3(read_floats(ctx, position, 3, format("{} POSITION", what)));
  const size_t nv = out->positions.size();
  auto check_count = [&](size_t n, const char* key) {
    if (n != nv) ctx.fail(format("{}: {} has {} elements but POSITION has {}", what, key, n, nv));
  };
  if (int a = attribute("NORMAL"); a >= 0) {
    out->normals = to_vec3(read_floats(ctx, a, 3, format("{} NORMAL", what)));
    check_count(out->normals.size(), "NORMAL");
  }
  if (int a = attribute("TEXCOORD_0"); a >= 0) {
    out->uvs = to_vec2(read_floats(ctx, a, 2, format("{} TEXCOORD_0", what)));
    check_count(out->uvs.size(), "TEXCOORD_0");
  }
  if (uses_uv_set_1(ctx.scene.materials[static_cast<size_t>(out->material)])) {
    if (int a = attribute("TEXCOORD_1"); a >= 0) {
      out->uvs1 = to_vec2(read_floats(ctx, a, 2, format("{} TEXCOORD_1", what)));
      check_count(out->uvs1.size(), "TEXCOORD_1");
    } else {
      ctx.warn_once(format("uv1:{}", mesh_index),
                    format("mesh '{}': its material uses TEXCOORD_1, which the mesh does not have",
                           mesh_name));
    }
  }
  if (attribute("COLOR_0") >= 0)
    ctx.warn_once("COLOR_0", "vertex colours (COLOR_0) are not supported and are ignored");
  if (attribute("JOINTS_0") >= 0)
    ctx.warn_once(
        "skin",
        "skinning is not supported: skinned meshes are placed by their node transforms only");
  if (!prim.targets.empty())
    ctx.warn_once("morph", "morph targets are not supported: meshes keep their base shape");

  // Indices (implicit 0..n-1 when absent), checked, then triangles.
  std::vector<uint32_t> idx;
  if (prim.indices >= 0) {
    idx = read_indices(ctx, prim.indices, format("{} indices", what));
    for (size_t i = 0; i < idx.size(); ++i)
      if (idx[i] >= nv)
        ctx.fail(format("{}: index {} (element {}) is out of range: the primitive has {} vertices",
                        what, idx[i], i, nv));
  } else {
    idx.resize(nv);
    for (size_t i = 0; i < nv; ++i) idx[i] = static_cast<uint32_t>(i);
  }
  out->triangles = triangulate(ctx, idx, mode, what);

  // Finite values (NaN/Inf is an error), unit normals, no degenerate triangles.
  validate_mesh(*out, ctx.file);
  size_t n_zero_normals = 0;
  for (Vec3f& n : out->normals) {
    float len = length(n);
    if (len > 0)
      n = n / len;  // quantized (KHR_mesh_quantization) normals are not exactly unit
    else
      ++n_zero_normals;
  }
  if (n_zero_normals > 0) {
    log_warn("{}: mesh '{}': {} zero-length normals; the mesh is shaded with flat normals",
             ctx.file, out->name, n_zero_normals);
    out->normals.clear();
  }
  remove_degenerate_triangles(*out, ctx.file);
  if (out->triangles.empty()) {
    ctx.warn_once(format("empty:{}:{}", mesh_index, p),
                  format("{} has no triangles left; skipped", what));
    return false;
  }
  if (out->normals.empty() && ctx.options.smooth_missing_normals)
    out->normals = compute_vertex_normals(*out);
  return true;
}

}  // namespace

std::vector<int> convert_mesh(Context& ctx, int gltf_mesh) {
  const tinygltf::Mesh& gm = ctx.model.meshes[static_cast<size_t>(gltf_mesh)];
  std::vector<int> out;
  for (size_t p = 0; p < gm.primitives.size(); ++p) {
    Mesh mesh;
    if (!convert_primitive(ctx, gltf_mesh, p, &mesh)) continue;
    out.push_back(static_cast<int>(ctx.scene.meshes.size()));
    ctx.scene.meshes.push_back(std::move(mesh));
  }
  return out;
}

}  // namespace nrlab::gltf
