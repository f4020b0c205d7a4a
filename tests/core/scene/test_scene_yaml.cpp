// YAML scene files, primitives and built-in scenes.
#include <map>

#include "core/scene/load.h"
#include "core/scene/primitives.h"
#include "tests/testing/testing.h"

namespace nrlab {
namespace {

// Every edge of a closed, consistently oriented mesh appears exactly once in each direction.
// Vertices are compared by position, so seam duplicates count as the same vertex.
bool is_closed_and_oriented(const Mesh& m) {
  std::map<std::pair<std::array<float, 3>, std::array<float, 3>>, int> edges;
  auto key = [&](uint32_t i) {
    return std::array<float, 3>{m.positions[i].x, m.positions[i].y, m.positions[i].z};
  };
  for (const auto& t : m.triangles) {
    uint32_t v[3] = {t.x, t.y, t.z};
    for (int e = 0; e < 3; ++e) edges[{key(v[e]), key(v[(e + 1) % 3])}]++;
  }
  for (const auto& [e, n] : edges) {
    if (n != 1) return false;
    auto it = edges.find({e.second, e.first});
    if (it == edges.end() || it->second != 1) return false;
  }
  return true;
}

// Outward orientation: the signed volume is positive.
double signed_volume(const Mesh& m) {
  double v = 0;
  for (const auto& t : m.triangles)
    v += dot(m.positions[t.x], cross(m.positions[t.y], m.positions[t.z])) / 6.0;
  return v;
}

TEST(Primitives, ClosedShapesAreWatertightAndOutward) {
  struct Case {
    const char* name;
    Mesh mesh;
    double volume;
  };
  Case cases[] = {
      {"uv_sphere", make_uv_sphere({0, 0, 0}, 1, 64, 32), 4.0 / 3.0 * 3.14159265},
      {"icosphere", make_icosphere({0, 0, 0}, 1, 4), 4.0 / 3.0 * 3.14159265},
      {"box", make_box({0, 0, 0}, {1, 2, 3}), 6.0},
      {"cylinder", make_cylinder({0, 0, 0}, {0, 1, 0}, 0.5f, 2, 64, true), 3.14159265 * 0.25 * 2},
  };
  for (const auto& c : cases) {
    // The box's faces do not share vertices, but their corner positions coincide exactly.
    EXPECT_TRUE(is_closed_and_oriented(c.mesh)) << c.name;
    EXPECT_NEAR(signed_volume(c.mesh), c.volume, 0.01 * c.volume) << c.name;
    for (size_t i = 0; i < c.mesh.triangle_count(); ++i)
      EXPECT_GT(c.mesh.triangle_area(i), 0) << c.name;
    // Shading normals agree with the winding.
    for (const auto& t : c.mesh.triangles) {
      Vec3f ng = cross(c.mesh.positions[t.y] - c.mesh.positions[t.x],
                       c.mesh.positions[t.z] - c.mesh.positions[t.x]);
      EXPECT_GT(dot(ng, c.mesh.normals[t.x]), 0) << c.name;
    }
  }
  Mesh flipped = make_box({0, 0, 0}, {1, 1, 1});
  flip_faces(flipped);
  EXPECT_LT(signed_volume(flipped), 0);
  EXPECT_EQ(make_icosphere({0, 0, 0}, 1, 2).triangle_count(), 320u);
}

TEST(Primitives, OpenShapesFaceTheirNormal) {
  Mesh q = make_quad({0, 1, 0}, {0, -1, 0}, {2, 1});
  Mesh d = make_disk({0, 0, 0}, {1, 0, 0}, 1, 32);
  Mesh p = make_polygon({{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}});
  for (const Mesh* m : {&q, &d, &p}) {
    Vec3f n = m->normals[0];
    for (const auto& t : m->triangles) {
      Vec3f ng =
          cross(m->positions[t.y] - m->positions[t.x], m->positions[t.z] - m->positions[t.x]);
      EXPECT_GT(dot(ng, n), 0);
    }
  }
  EXPECT_EQ(p.normals[0], Vec3f(0, 0, 1));
  EXPECT_THROW(make_polygon({{0, 0, 0}, {1, 0, 0}, {2, 0, 0}}), InputError);
  Mesh mirrored = make_quad({0, 0, 0}, {0, 1, 0}, {1, 1});
  transform_mesh(mirrored, Transform::scale({-1, 1, 1}));
  const auto& t = mirrored.triangles[0];
  Vec3f ng = cross(mirrored.positions[t.y] - mirrored.positions[t.x],
                   mirrored.positions[t.z] - mirrored.positions[t.x]);
  EXPECT_GT(dot(ng, mirrored.normals[0]), 0);
}

TEST(SceneYaml, EveryBuiltinSceneLoads) {
  auto names = builtin_scene_names();
  for (const char* expected : {"benchmark_object", "cornell_box", "glass_caustics", "glossy_metal",
                               "thin_wall_leak", "white_furnace"})
    EXPECT_NE(std::find(names.begin(), names.end(), expected), names.end()) << expected;
  for (const auto& name : names) {
    Scene s = load_scene("builtin:" + name);
    SceneStats st = s.stats();
    EXPECT_GT(st.triangles, 0u) << name;
    EXPECT_EQ(s.cameras.size(), 1u) << name;
    EXPECT_TRUE(st.emissive_triangles > 0 || !s.lights.empty() || s.environment.present()) << name;
  }
  Scene bench = load_scene("builtin:benchmark_object");
  Bounds3f b = bench.bounds();
  EXPECT_GE(b.min.x, -1.f);
  EXPECT_GE(b.min.y, -1.f);
  EXPECT_GE(b.min.z, -1.f);
  EXPECT_LE(b.max.x, 1.f);
  EXPECT_LE(b.max.y, 1.f);
  EXPECT_LE(b.max.z, 1.f);
  EXPECT_EQ(bench.textures.size(), 4u);
  Scene cornell = load_scene("builtin:cornell_box");
  EXPECT_EQ(cornell.stats().emissive_triangles, 2u);
  EXPECT_NEAR(cornell.cameras[0].fov_y_deg, 39.3077f, 1e-4f);
  NR_EXPECT_THROW_MSG(load_scene("builtin:cornel_box"), InputError, "did you mean 'cornell_box'?");
}

TEST(SceneYaml, ObjectsMaterialsLightsAndInstances) {
  testing::ScratchDir dir;
  auto path = dir.write("s.yaml", R"(
name: test
materials:
  - {name: red, type: diffuse, base_color: [0.8, 0.1, 0.1]}
  - {name: gold, type: conductor, preset: gold, roughness: 0.1}
  - {name: glass, type: dielectric, ior: 1.33}
objects:
  - {name: ball, type: icosphere, radius: 0.5, subdivisions: 2, material: red}
  - {name: ball2, type: instance, of: ball, transform: {translate: [2, 0, 0]}}
  - {name: ground, type: quad, size: [10, 10], material: {type: pbr, metallic: 1, roughness: 0.3}}
  - {name: pane, type: box, size: [1, 1, 0.1], material: glass,
     transform: [{scale: 2}, {rotate: {axis: [0, 1, 0], degrees: 90}}, {translate: [0, 1, 0]}]}
lights:
  - {type: point, position: [0, 5, 0], power: 100, color: [1, 0.5, 0.25]}
  - {type: spot, position: [0, 3, 0], look_at: [0, 0, 0], intensity: 10, outer_angle: 20, inner_angle: 10}
  - {type: directional, direction: [0, -1, 0], irradiance: [3, 3, 3]}
environment: {type: constant, radiance: 0.2}
camera: {position: [0, 1, 5], look_at: [0, 0, 0], fov: 50}
)");
  Scene s = load_scene(path.string());
  EXPECT_EQ(s.meshes.size(), 3u);  // the instance reuses the ball's mesh
  ASSERT_EQ(s.instances.size(), 4u);
  EXPECT_EQ(s.instances[1].mesh, s.instances[0].mesh);
  EXPECT_EQ(s.instances[1].world_from_object.point({0, 0, 0}), Vec3f(2, 0, 0));
  // The pane is scaled, then rotated, then moved: its local +z ends up along +x, 2 units long.
  const Transform& pane = s.instances[3].world_from_object;
  Vec3f pz = pane.vector({0, 0, 1});
  EXPECT_NEAR(pz.x, 2.f, 1e-5f);
  EXPECT_NEAR(pane.point({0, 0, 0}).y, 1.f, 1e-6f);
  EXPECT_EQ(s.materials.size(), 4u);  // three named + one inline
  EXPECT_EQ(s.materials[1].type, MaterialType::Conductor);
  EXPECT_FLOAT_EQ(s.materials[1].eta.x, 0.143f);
  EXPECT_TRUE(s.materials[2].is_transmissive());
  ASSERT_EQ(s.lights.size(), 3u);
  EXPECT_NEAR(s.lights[0].intensity.x, 100.f / (4 * kPi), 1e-4f);
  EXPECT_NEAR(s.lights[0].intensity.z, 25.f / (4 * kPi), 1e-4f);
  EXPECT_NEAR(s.lights[1].direction.y, -1.f, 1e-6f);
  EXPECT_EQ(s.lights[2].type, Light::Type::Directional);
  EXPECT_EQ(s.environment.radiance, Rgb(0.2f));
  EXPECT_EQ(s.stats().triangles, 2u * 320u + 2u + 12u);
}

TEST(SceneYaml, ErrorsNameFileLineAndKey) {
  testing::ScratchDir dir;
  struct Case {
    std::string yaml;
    std::string message;
  };
  const Case cases[] = {
      {"objects:\n  - {type: sphere, radius: 1, material: nope}\nmaterials:\n  - {name: red}\n",
       "s.yaml:2:41: key 'objects.0.material': unknown material 'nope'"},
      {"materials:\n  - {name: red}\nobjects:\n  - {type: sphere, raduis: 2, material: red}\n",
       "key 'objects.0.raduis': unknown key, or not used by this component (did you mean "
       "'radius'?)"},
      {"materials:\n  - {name: red}\nobjects:\n  - {type: sphear, material: red}\n",
       "unknown value 'sphear' (did you mean 'sphere'?)"},
      {"materials:\n  - {name: red}\nobjects:\n  - {type: sphere, radius: -1, material: red}\n",
       "key 'objects.0.radius': must be positive"},
      {"materials:\n  - {name: red, base_color: [1, 2]}\n", "expected a list of 3 numbers"},
      {"materials:\n  - {name: red, type: diffuse, roughness: 0.5}\n",
       "key 'materials.0.roughness'"},
      {"materials:\n  - {name: red}\n", "the scene is empty"},
      {"objects: 3\n", "expected a list"},
      {"materials:\n  - {name: red}\n  - {name: red}\n", "material 'red' is defined twice"},
      {"materials:\n  - {name: red}\nobjects:\n  - {type: box, material: red, transform: {scale: "
       "0}}\n",
       "scale must be finite and non-zero"},
      {"lights:\n  - {type: point}\n", "key 'lights.0.position': required key is missing"},
      {"camera: {position: [0, 0, 0], look_at: [0, 0, 0]}\n", "key 'camera.look_at'"},
      {"materials: [{name: m}]\nobjects:\n  - {type: polygon, material: m, vertices: "
       "[[0,0,0],[1,0,0],[2,0,0]]}\n",
       "collinear"},
      {"materials: [{name: m, base_color: [.nan, 0, 0]}]\n", "NaN is not a valid value"},
      {"objects: [\n", "malformed YAML"},
  };
  for (const auto& c : cases) {
    auto path = dir.write("s.yaml", c.yaml);
    try {
      load_scene(path.string());
      ADD_FAILURE() << "no error for:\n" << c.yaml;
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find(c.message), std::string::npos)
          << e.what() << "\nexpected: " << c.message;
      EXPECT_NE(std::string(e.what()).find("s.yaml"), std::string::npos) << e.what();
    }
  }
  NR_EXPECT_THROW_MSG(load_scene((dir / "missing.yaml").string()), ConfigError,
                      "config file not found");
}

}  // namespace
}  // namespace nrlab
