// configs/README.md documents every key the code reads. This test exercises every config
// reader — every YAML file under configs/, every built-in scene, and every registered
// component of each family with its defaults — collects the keys read (Config's key log) and
// fails for each key that the README's table for that schema does not list.
//
// The README's format is described in tests/testing/config_docs.h. LibTorch components
// (encodings, networks, losses) are checked by tests/neural/test_neural_config_docs.cpp. The
// test lives with the application (tests/scripts/) because configs/ names components of every
// library (the quick-start render uses classical/'s ambient occlusion): register_all() fills
// the registries first.
// nrlab-test-labels: integration
#include "core/base/log.h"
#include "core/experiment/sweep_spec.h"
#include "core/image/image_io.h"
#include "core/render/integrator.h"
#include "core/render/render_job.h"
#include "core/sampling/sampler.h"
#include "core/scene/load.h"
#include "tests/testing/config_docs.h"
#include "tests/testing/testing.h"

namespace nrlab {
namespace {

// A one-triangle glTF (positions in a data URI) for the mesh-file readers.
const char* kTriangleGltf = R"({"asset": {"version": "2.0"},
  "buffers": [{"byteLength": 36, "uri": "data:application/octet-stream;base64,AAAAAAAAAAAAAAAAAACAPwAAAAAAAAAAAAAAAAAAgD8AAAAA"}],
  "bufferViews": [{"buffer": 0, "byteLength": 36}],
  "accessors": [{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3",
                 "min": [0, 0, 0], "max": [1, 1, 0]}],
  "meshes": [{"primitives": [{"attributes": {"POSITION": 0}}]}],
  "nodes": [{"mesh": 0}], "scenes": [{"nodes": [0]}], "scene": 0})";

// Loads a scene document that uses every object, material, texture and light type.
void exercise_scene_readers(const testing::ScratchDir& dir) {
  // Readers of files: image textures, environment maps, OBJ and glTF objects.
  write_image(dir / "t.png", Image(2, 2, 3, 0.5f));
  write_image(dir / "sky.hdr", Image(4, 2, 3, 1.f));
  dir.write("tri.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
  dir.write("tri.gltf", kTriangleGltf);
  dir.write("files.yaml",
            "textures: [{name: t, type: image, file: t.png, color_space: linear}]\n"
            "materials: [{name: m}]\n"
            "objects:\n"
            "  - {type: mesh, file: tri.obj, smooth_normals: true, flip_normals: true}\n"
            "  - {type: mesh, file: tri.gltf, material: m, lumens_per_watt: 683}\n"
            "environment: {type: image, file: sky.hdr, scale: 1, rotation: 0}\n");
  load_scene((dir / "files.yaml").string());

  std::string yaml = "materials:\n";
  for (const char* t : {"diffuse", "phong", "blinn_phong", "dielectric", "mirror", "pbr"})
    yaml += format("  - {{name: m_{}, type: {}}}\n", t, t);
  yaml +=
      "  - {name: pbr_glass, type: pbr, transmission: 1}\n"
      "  - {name: c1, type: conductor, preset: gold}\n"
      "  - {name: c2, type: conductor, fresnel: schlick}\n"
      "  - {name: c3, type: conductor}\n"
      "  - {name: tex, type: diffuse, base_color_texture: t_checker, normal_texture: t_noise}\n"
      "textures:\n";
  for (const char* t : {"checker", "stripes", "grid", "noise", "gradient"})
    yaml += format("  - {{name: t_{}, type: {}, resolution: [4, 4]}}\n", t, t);
  yaml += "objects:\n";
  for (const char* t : {"sphere", "icosphere", "box", "quad", "disk", "cylinder"})
    yaml += format("  - {{name: o_{}, type: {}, material: m_diffuse}}\n", t, t);
  yaml +=
      "  - {type: polygon, material: m_diffuse, vertices: [[0,0,0],[1,0,0],[0,1,0]]}\n"
      "  - {type: instance, of: o_box, transform: [{translate: [1, 0, 0]}]}\n"
      "  - {type: box, material: {type: diffuse}, transform: {matrix: [1,0,0,0, 0,1,0,0, 0,0,1,0, "
      "0,0,0,1],"
      " scale: 1, rotate: {axis: [0,1,0], degrees: 1}, translate: [0,0,0]}}\n"
      "lights:\n"
      "  - {type: point, position: [0, 1, 0], power: 1}\n"
      "  - {type: point, position: [0, 1, 0]}\n"
      "  - {type: spot, position: [0, 1, 0], look_at: [0, 0, 0]}\n"
      "  - {type: spot, position: [0, 1, 0], power: 1}\n"
      "  - {type: directional}\n"
      "environment: {type: constant}\n"
      "camera: {type: orthographic}\n";
  load_scene(Config::parse(yaml, "<docs test>", "scene"), "<docs test>");
  load_scene(
      Config::parse("camera: {matrix: [1,0,0,0, 0,1,0,0, 0,0,1,5, 0,0,0,1], convention: opencv}\n"
                    "materials: [{name: m}]\nobjects: [{type: box, material: m}]\n",
                    "<docs test>", "scene"),
      "<docs test>");
}

TEST(ConfigDocs, EveryKeyTheCodeReadsIsDocumented) {
  testing::ScratchDir dir;
  set_log_level(LogLevel::Warn);
  // 1. Every YAML file under configs/: render configs run at a tiny size; scenes load.
  for (const auto& entry : fs::recursive_directory_iterator(testing::source_dir() / "configs")) {
    if (entry.path().extension() != ".yaml") continue;
    std::string rel = fs::relative(entry.path(), testing::source_dir() / "configs").string();
    SCOPED_TRACE(rel);
    if (rel.rfind("render/", 0) == 0) {
      if (entry.path().filename() == "base.yaml") continue;
      Config cfg = Config::load(entry.path(), "render");
      cfg.apply_overrides({"film.resolution=[8,8]", "sampler.spp=1", "threads=1"});
      run_render_job(cfg, dir / entry.path().stem().string(), "");
    } else if (rel.rfind("scenes/", 0) == 0) {
      load_scene(entry.path().string());
    } else if (rel.rfind("sweeps/", 0) == 0) {
      load_sweep_spec(entry.path());
    }
  }
  // A sweep spec with every kind of axis and every section; a render against a reference.
  dir.write("base.yaml", "scene: builtin:cornell_box\n");
  load_sweep_spec(dir.write(
      "sweep.yaml",
      "name: s\ncommand: render\nbase: base.yaml\nset: {sampler.spp: 1}\nseed_key: sampler.seed\n"
      "seed_start: 0\nrepeats: 2\nreference: {set: {sampler.spp: 4}, key: metrics.reference, "
      "output: image.exr}\n"
      "axes:\n  - grid: {film.filter: [box]}\n  - zip: {a: [1], b: [2]}\n"
      "  - random: {samples: 1, seed: 0, keys: {c: {uniform: [0, 1]}, d: {log_uniform: [1, 2]},"
      " e: {int: [1, 2]}, f: {choice: [x]}}}\n"
      "resources: {threads: 1, memory: 1G, time_minutes: 5}\n"
      "slurm: {partition: p, max_parallel: 2, retries: 1, sbatch_args: [--account=a]}\n"
      "report: {metric: rmse, better: lower}\n"));
  write_image(dir / "ref.exr", Image(8, 8, 3, 0.5f));
  {
    Config cfg = Config::parse("scene: builtin:cornell_box\nfilm: {resolution: [8, 8]}\n"
                               "sampler: {spp: 1}\nthreads: 1\n",
                               "<docs test>", "render");
    cfg.apply_override("metrics.reference=" + (dir / "ref.exr").string());
    run_render_job(cfg, dir / "with_reference", "");
  }
  // 2. Every registered component with its defaults.
  for (const auto& name : integrator_registry().names()) {
    Config cfg = Config::parse("integrator: {type: " + name + "}\n", "<docs test>", "render");
    create_integrator(cfg.child("integrator"));
  }
  for (const auto& name : sampler_registry().names()) {
    Config cfg = Config::parse("sampler: {type: " + name + "}\n", "<docs test>", "render");
    create_sampler(cfg.child("sampler"));
  }
  // 3. Every scene reader.
  exercise_scene_readers(dir);
  set_log_level(LogLevel::Info);

  // Every schema read here; unit-test schemas (names containing "test") are not documented.
  std::set<std::string> schemas;
  for (const auto& [key, info] : config_keys_read()) {
    std::string schema = key.substr(0, key.find(':'));
    if (schema.find("test") == std::string::npos) schemas.insert(schema);
  }
  const int undocumented = testing::report_undocumented_keys(schemas);
  EXPECT_EQ(undocumented, 0);
}

}  // namespace
}  // namespace nrlab
