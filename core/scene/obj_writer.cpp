#include "core/scene/obj_writer.h"

#include <cctype>
#include <cstdio>
#include <cstdlib>
#include <set>
#include <string>

#include "core/base/format.h"

namespace nrlab {

namespace {

/// Appends printf-formatted text (integers and strings; floats go through num()).
template <class... Args>
void append(std::string& out, const char* fmt, Args... args) {
  char buf[256];
  int n = std::snprintf(buf, sizeof buf, fmt, args...);
  out.append(buf, static_cast<size_t>(std::min(n, static_cast<int>(sizeof buf) - 1)));
}

/// The shortest decimal text that reads back as exactly `v` (at most 9 significant digits).
std::string num(float v) {
  char buf[32];
  for (int precision = 6; precision < 9; ++precision) {
    std::snprintf(buf, sizeof buf, "%.*g", precision, static_cast<double>(v));
    if (std::strtof(buf, nullptr) == v) return buf;
  }
  std::snprintf(buf, sizeof buf, "%.9g", static_cast<double>(v));
  return buf;
}

/// "key x y z\n".
void append_vec(std::string& out, const char* key, const Vec3f& c) {
  out += key;
  for (int i = 0; i < 3; ++i) out += ' ' + num(c[i]);
  out += '\n';
}

/// A name without whitespace (OBJ statements are whitespace-separated).
std::string sanitize(const std::string& name) {
  std::string s = name;
  for (char& c : s)
    if (std::isspace(static_cast<unsigned char>(c))) c = '_';
  return s;
}

/// Phong exponent with roughly the lobe width of GGX with perceptual roughness `r`.
float exponent_from_roughness(float r) {
  float alpha = r * r;
  return alpha < 0.01f ? 10000.f : std::min(10000.f, 2.f / (alpha * alpha) - 2.f);
}

/// Normal-incidence reflectance of a conductor with complex index eta + i k.
Rgb conductor_f0(const Rgb& eta, const Rgb& k) {
  Rgb f;
  for (int i = 0; i < 3; ++i) f[i] = (sqr(eta[i] - 1) + sqr(k[i])) / (sqr(eta[i] + 1) + sqr(k[i]));
  return f;
}

void write_material(std::string& out, const Scene& scene, const Material& m,
                    const std::string& name) {
  append(out, "newmtl %s\n", name.c_str());
  Rgb kd(0.f), ks(0.f);
  float ns = 0.f, ior = 0.f;
  int illum = 1;
  switch (m.type) {
    case MaterialType::Diffuse:
      kd = m.base_color;
      break;
    case MaterialType::Phong:
    case MaterialType::BlinnPhong:
      illum = 2, kd = m.base_color, ks = m.specular, ns = m.exponent;
      break;
    case MaterialType::Mirror:
      illum = 3, ks = m.base_color;
      break;
    case MaterialType::Dielectric:
      illum = 7, ior = m.ior;
      break;
    case MaterialType::Conductor:
      illum = 2, ks = m.use_schlick ? m.base_color : conductor_f0(m.eta, m.k);
      ns = exponent_from_roughness(m.roughness);
      break;
    case MaterialType::Pbr:
      if (m.is_transmissive()) {
        illum = 7, ior = m.ior;
      } else {
        illum = 2, kd = m.base_color * (1.f - m.metallic);
        ks = lerp(m.metallic, Rgb(0.04f), m.base_color);
        ns = exponent_from_roughness(m.roughness);
      }
      break;
  }
  append_vec(out, "Kd", kd);
  append_vec(out, "Ks", ks);
  if (illum == 2) out += "Ns " + num(ns) + "\n";
  if (ior > 0) out += "Ni " + num(ior) + "\n";
  append_vec(out, "Ke", m.emitted_radiance());
  if (m.alpha < 1.f && illum != 7) out += "d " + num(m.alpha) + "\n";
  append(out, "illum %d\n", illum);
  // A texture decoded from a file on disk can be referenced; embedded images cannot.
  if (m.base_color_texture.valid() &&
      static_cast<size_t>(m.base_color_texture.texture) < scene.textures.size()) {
    const std::string& src =
        scene.textures[static_cast<size_t>(m.base_color_texture.texture)].source;
    std::error_code ec;
    if (!src.empty() && fs::is_regular_file(src, ec))
      out += "map_Kd " + fs::absolute(src).string() + "\n";
  }
  out += "\n";
}

}  // namespace

void write_obj(const Scene& scene, const fs::path& obj) {
  fs::path mtl = obj;
  mtl.replace_extension(".mtl");

  // Unique, whitespace-free material names.
  std::vector<std::string> names(scene.materials.size());
  std::set<std::string> used;
  for (size_t i = 0; i < scene.materials.size(); ++i) {
    std::string n = sanitize(scene.materials[i].name);
    if (n.empty() || used.count(n)) n = format("{}_{}", n.empty() ? "material" : n, i);
    used.insert(n);
    names[i] = n;
  }
  std::string m_text =
      format("# nrlab write_obj: {} materials of {}\n\n", scene.materials.size(), scene.source);
  for (size_t i = 0; i < scene.materials.size(); ++i)
    write_material(m_text, scene, scene.materials[i], names[i]);

  // Geometry: one block per instance in world space, indices running over the whole file.
  std::string o_text = format("# nrlab write_obj: {} instances of {}, world space\nmtllib {}\n",
                              scene.instances.size(), scene.source, mtl.filename().string());
  // OBJ indices are 1-based and count v, vt and vn lines separately.
  size_t v_base = 1, vt_base = 1, vn_base = 1;
  for (const Instance& inst : scene.instances) {
    const Mesh& mesh = scene.meshes[static_cast<size_t>(inst.mesh)];
    const Transform& t = inst.world_from_object;
    append(o_text, "o %s\n", sanitize(inst.name.empty() ? mesh.name : inst.name).c_str());
    for (const Vec3f& p : mesh.positions) append_vec(o_text, "v", t.point(p));
    for (const Vec2f& uv : mesh.uvs)  // back to OBJ's bottom-left origin
      o_text += "vt " + num(uv.x) + ' ' + num(1.f - uv.y) + '\n';
    for (const Vec3f& n : mesh.normals) {
      Vec3f w = t.normal(n);
      float len = length(w);
      if (len > 0) w = w / len;
      append_vec(o_text, "vn", w);
    }
    if (mesh.material >= 0)
      append(o_text, "usemtl %s\n", names[static_cast<size_t>(mesh.material)].c_str());
    const bool has_uv = !mesh.uvs.empty(), has_n = !mesh.normals.empty();
    // A mirroring transform turns the object-space counter-clockwise order clockwise.
    const bool reverse = t.swaps_handedness();
    for (const Vec3u& tri : mesh.triangles) {
      o_text += 'f';
      for (int k = 0; k < 3; ++k) {
        const int corner = reverse && k > 0 ? 3 - k : k;
        const size_t v = v_base + tri[corner], vt = vt_base + tri[corner],
                     vn = vn_base + tri[corner];
        if (has_uv && has_n)
          append(o_text, " %zu/%zu/%zu", v, vt, vn);
        else if (has_uv)
          append(o_text, " %zu/%zu", v, vt);
        else if (has_n)
          append(o_text, " %zu//%zu", v, vn);
        else
          append(o_text, " %zu", v);
      }
      o_text += '\n';
    }
    v_base += mesh.positions.size();
    vt_base += mesh.uvs.size();
    vn_base += mesh.normals.size();
  }

  // The MTL first: the OBJ never names a library that is not there.
  write_file_atomic(mtl, m_text);
  write_file_atomic(obj, o_text);
}

}  // namespace nrlab
