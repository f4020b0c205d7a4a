// The nrlab command line in-process: help, render end to end, info, and every kind of bad input
// giving exit code 2, one error line naming the file, and no output folder.
// nrlab-test-labels: integration
#include <fstream>

#include "core/base/json.h"
#include "core/base/log.h"
#include "core/image/image_io.h"
#include "scripts/cli/cli.h"
#include "tests/testing/testing.h"

namespace nrlab {
namespace {

struct CliResult {
  int code;
  std::string out, err;
};

CliResult run(const std::vector<std::string>& args) {
  ::testing::internal::CaptureStdout();
  ::testing::internal::CaptureStderr();
  int code = cli::run_main(args);
  CliResult r{code, ::testing::internal::GetCapturedStdout(),
              ::testing::internal::GetCapturedStderr()};
  return r;
}

std::string config_path(const std::string& rel) {
  return (testing::source_dir() / "configs" / rel).string();
}

TEST(Cli, HelpForEveryCommand) {
  CliResult main_help = run({"--help"});
  EXPECT_EQ(main_help.code, 0);
  for (const auto& name : cli::commands().names()) {
    EXPECT_NE(main_help.out.find(name), std::string::npos) << name;
    CliResult r = run({name, "--help"});
    EXPECT_EQ(r.code, 0) << name;
    EXPECT_NE(r.out.find("Usage: nrlab " + name), std::string::npos) << r.out;
    EXPECT_EQ(run({"help", name}).code, 0);
  }
  CliResult unknown = run({"rendr"});
  EXPECT_EQ(unknown.code, 2);
  EXPECT_NE(unknown.err.find("did you mean 'render'?"), std::string::npos) << unknown.err;
  EXPECT_EQ(run({}).code, 2);
  CliResult version = run({"--version"});
  EXPECT_EQ(version.code, 0);
  EXPECT_NE(version.out.find("git_revision"), std::string::npos);
}

TEST(Cli, RenderWritesImagesSummaryAndResolvedConfig) {
  testing::ScratchDir dir;
  auto out = dir / "run";
  CliResult r = run({"render", config_path("render/quickstart.yaml"), "film.resolution=[48,32]",
                     "sampler.spp=4", "--out", out.string(), "--log-level", "warn"});
  set_log_level(LogLevel::Info);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find(out.string()), std::string::npos) << r.out;
  for (const char* f : {"config.yaml", "image.exr", "image.png", "variance.exr", "summary.json"})
    EXPECT_TRUE(fs::exists(out / f)) << f;
  Image exr = read_image(out / "image.exr");
  EXPECT_EQ(exr.width(), 48);
  EXPECT_EQ(exr.height(), 32);
  EXPECT_EQ(exr.channels(), 4);
  EXPECT_TRUE(exr.all_finite());
  Json summary = Json::parse_file((out / "summary.json").string());
  EXPECT_EQ(summary.at("status").as_string(), "ok");
  EXPECT_EQ(summary.at("render").at("spp").as_int(), 4);
  EXPECT_EQ(summary.at("counters").at("render.camera_rays").as_int(), 48 * 32 * 4);
  EXPECT_GT(summary.at("phase_seconds").at("render").as_number(), 0);
  EXPECT_EQ(summary.at("provenance").at("libraries").at("embree").as_string().substr(0, 1), "3");
  EXPECT_TRUE(summary.at("provenance").at("libraries").find("libtorch"));
  // The resolved config renders the same image again (deterministic seeds).
  auto again = dir / "again";
  CliResult r2 = run(
      {"render", (out / "config.yaml").string(), "--out", again.string(), "--log-level", "warn"});
  set_log_level(LogLevel::Info);
  ASSERT_EQ(r2.code, 0) << r2.err;
  EXPECT_EQ(read_image(again / "image.exr").values(), exr.values());
  // No temporary files are left behind.
  for (auto& e : fs::directory_iterator(out))
    EXPECT_EQ(e.path().filename().string().find(".tmp"), std::string::npos);
}

TEST(Cli, InfoPrintsSceneStatistics) {
  CliResult r = run({"info", "builtin:cornell_box"});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("triangles    32"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("2 emissive triangles"), std::string::npos) << r.out;
  CliResult j = run({"info", "builtin:glossy_metal", "--json"});
  ASSERT_EQ(j.code, 0) << j.err;
  Json info = Json::parse(j.out);
  EXPECT_EQ(info.at("materials").at("conductor").as_int(), 3);
  // Without a scene: the registered components (tests/scripts/test_registered_components.cpp).
  EXPECT_EQ(run({"info"}).code, 0);
  EXPECT_EQ(run({"info", "builtin:cornell_box", "builtin:white_furnace"}).code, 2);
  EXPECT_EQ(run({"info", "builtin:cornell_box", "--jsn"}).code, 2);
}

// Every bad input: exit code 2, one line on stderr that names the file (and line or key), and no
// run folder.
TEST(Cli, BadInputFailsCleanlyWithExitCode2) {
  testing::ScratchDir dir;
  dir.write("malformed.yaml", "scene: builtin:cornell_box\nfilm: {resolution: [8, 8]\n");
  dir.write("unknown_key.yaml", "scene: builtin:cornell_box\nsampler:\n  spp: 1\n  sede: 2\n");
  dir.write("wrong_type.yaml", "scene: builtin:cornell_box\nsampler:\n  spp: many\n");
  dir.write("missing_scene.yaml", "scene: does_not_exist.yaml\n");
  dir.write("empty_scene.yaml", "scene:\n  materials: [{name: m}]\n");
  dir.write("nan_vertex.yaml",
            "scene:\n  materials: [{name: m}]\n  objects: [{type: polygon, material: m, vertices: "
            "[[0, 0, 0], [1, .nan, 0], [0, 1, 0]]}]\n");
  dir.write("degenerate.yaml",
            "scene:\n  materials: [{name: m}]\n  objects: [{type: polygon, material: m, vertices: "
            "[[0, 0, 0], [1, 1, 1], [2, 2, 2]]}]\n");
  dir.write("no_meshes.gltf",
            R"({"asset": {"version": "2.0"}, "nodes": [{}], "scenes": [{"nodes": [0]}]})");
  dir.write("gltf_scene.yaml", "scene: no_meshes.gltf\ncamera: {position: [0, 0, 5]}\n");
  dir.write("inside.yaml",
            "scene:\n  materials: [{name: m, double_sided: false}]\n  objects: [{type: sphere, "
            "radius: 2, material: m}]\n"
            "  camera: {position: [0, 0, 0.5], look_at: [0, 0, 0]}\n");
  dir.write("no_camera.yaml",
            "scene:\n  materials: [{name: m}]\n  objects: [{type: box, material: m}]\n");
  struct Case {
    std::string file;
    std::vector<std::string> extra;
    std::string message;
  };
  const Case cases[] = {
      {"malformed.yaml", {}, "malformed.yaml:3:1: malformed YAML"},
      {"unknown_key.yaml",
       {},
       "unknown_key.yaml:4:3: key 'sampler.sede': unknown key, or not used by this component (did "
       "you mean 'seed'?)"},
      {"wrong_type.yaml",
       {},
       "wrong_type.yaml:3:8: key 'sampler.spp': expected an integer, found 'many'"},
      {"missing_scene.yaml", {}, "does_not_exist.yaml: config file not found"},
      {"empty_scene.yaml", {}, "the scene is empty"},
      {"nan_vertex.yaml", {}, "NaN is not a valid value"},
      {"degenerate.yaml", {}, "polygon corners are collinear"},
      {"gltf_scene.yaml", {}, "no_meshes.gltf"},
      {"inside.yaml", {}, "the camera at [0, 0, 0.5] is inside the closed object"},
      {"no_camera.yaml", {}, "key 'camera': the scene defines no camera"},
      {"unknown_key.yaml",
       {"sampler.sede=3", "integrator.type=aoo"},
       "unknown integrator 'aoo' (did you mean 'ao'?)"},
      {"missing_file.yaml", {}, "missing_file.yaml: config file not found"},
  };
  for (const auto& c : cases) {
    SCOPED_TRACE(c.file);
    auto out = dir / ("out-" + c.file);
    std::vector<std::string> args = {"render", (dir / c.file).string(), "--out", out.string()};
    args.insert(args.end(), c.extra.begin(), c.extra.end());
    CliResult r = run(args);
    EXPECT_EQ(r.code, 2) << r.err;
    EXPECT_NE(r.err.find(c.message), std::string::npos) << r.err;
    EXPECT_EQ(r.err.rfind("nrlab: error: ", 0), 0u) << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    EXPECT_FALSE(fs::exists(out)) << "bad input must not create the output folder";
  }
  EXPECT_EQ(run({"render", config_path("render/quickstart.yaml"), "--threads", "x"}).code, 2);
  EXPECT_EQ(run({"render", config_path("render/quickstart.yaml"), "--bogus"}).code, 2);
}

}  // namespace
}  // namespace nrlab
