// A scene loaded with its accelerator, lights and first camera: what an integrator test renders.
#pragma once

#include <memory>
#include <string>

#include "core/accel/embree_scene.h"
#include "core/camera/camera.h"
#include "core/config/config.h"
#include "core/lights/light.h"
#include "core/render/integrator.h"
#include "core/scene/scene.h"

namespace nrlab::testing {

struct RenderFixture {
  Scene scene;
  std::unique_ptr<EmbreeScene> accel;
  std::unique_ptr<LightSet> lights;
  std::unique_ptr<Camera> camera;
  RenderContext ctx() const { return {scene, *accel, *camera, lights.get()}; }
};

/// Loads the scene named by `spec` (builtin:NAME or a file) and its first camera at `res`.
RenderFixture make_render_fixture(const std::string& spec, Vec2i res);
/// The same for a scene already loaded (its first camera at `res`).
RenderFixture make_render_fixture(Scene scene, Vec2i res);

/// A config from YAML text (schema "", not documented), for component configs in tests.
Config yaml_config(const std::string& text);

}  // namespace nrlab::testing
