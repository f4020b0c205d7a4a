# White furnace: a diffuse sphere in a uniform environment of radiance 1. With albedo 1 every
# pixel must render exactly 1 (energy conservation). With albedo a the sphere renders a: it is
# convex, so light it reflects never hits it again and one bounce is the whole answer (pixels
# on its silhouette mix a and the background 1 by coverage). The a / (1 - a) series belongs to
# a closed room seen from inside (tests/core/render/test_path_tracer.cpp,
# FurnaceWithHalfAlbedoMatchesTheSeries). Override the albedo with materials.0.base_color=0.5.
name: white_furnace
camera:
  position: [0, 0, 4]
  look_at: [0, 0, 0]
  fov: 40
materials:
  - {name: white, type: diffuse, base_color: [1, 1, 1]}
objects:
  - {name: sphere, type: sphere, radius: 1, segments: 128, rings: 64, material: white}
environment:
  type: constant
  radiance: [1, 1, 1]
