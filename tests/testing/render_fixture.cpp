#include "tests/testing/render_fixture.h"

#include "core/scene/load.h"

namespace nrlab::testing {

RenderFixture make_render_fixture(const std::string& spec, Vec2i res) {
  return make_render_fixture(load_scene(spec), res);
}

RenderFixture make_render_fixture(Scene scene, Vec2i res) {
  RenderFixture f;
  f.scene = std::move(scene);
  f.accel = std::make_unique<EmbreeScene>(f.scene);
  f.lights = std::make_unique<LightSet>(f.scene);
  f.camera = std::make_unique<Camera>(f.scene.cameras.at(0), res);
  return f;
}

Config yaml_config(const std::string& text) {
  return Config::parse(text, "<test>", "");
}

}  // namespace nrlab::testing
