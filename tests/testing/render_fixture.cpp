#include "tests/testing/render_fixture.h"

#include "core/scene/load.h"

namespace nrlab::testing {

RenderFixture make_render_fixture(const std::string& spec, Vec2i res) {
  RenderFixture f;
  f.scene = load_scene(spec);
  f.accel = std::make_unique<EmbreeScene>(f.scene);
  f.lights = std::make_unique<LightSet>(f.scene);
  f.camera = std::make_unique<Camera>(f.scene.cameras[0], res);
  return f;
}

Config yaml_config(const std::string& text) {
  return Config::parse(text, "<test>", "");
}

}  // namespace nrlab::testing
