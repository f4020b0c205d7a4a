# White furnace: a diffuse sphere in a uniform environment of radiance 1. With albedo 1 every
# pixel must render exactly 1 (energy conservation); with albedo a the sphere renders
# a / (1 - a) * ... (see the path tracer's tests). Override the albedo with
# materials.0.base_color=0.5.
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
