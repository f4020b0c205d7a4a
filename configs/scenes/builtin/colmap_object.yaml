# A scene for structure from motion (nrlab colmap's synthetic check): objects inside [-1, 1]^3
# on a ground plane, every surface covered by value noise of its own colours and frequencies.
# SIFT needs corners that do not repeat: a periodic checker or grid matches itself one cell
# away and defeats the matcher. Lit by a point light and a grey environment.
name: colmap_object
camera:
  position: [0, 1.2, 3.5]
  look_at: [0, 0, 0]
  fov: 40
textures:
  - {name: ground_noise, type: noise, frequency: 48, octaves: 4, seed: 3, resolution: [2048, 2048], color_a: [0.15, 0.12, 0.1], color_b: [0.95, 0.9, 0.8]}
  - {name: sphere_noise, type: noise, frequency: 24, octaves: 4, seed: 11, resolution: [1024, 1024], color_a: [0.1, 0.15, 0.45], color_b: [0.95, 0.85, 0.6]}
  - {name: box_noise, type: noise, frequency: 24, octaves: 4, seed: 23, resolution: [1024, 1024], color_a: [0.5, 0.1, 0.1], color_b: [0.95, 0.95, 0.85]}
  - {name: cylinder_noise, type: noise, frequency: 24, octaves: 4, seed: 31, resolution: [1024, 1024], color_a: [0.1, 0.4, 0.15], color_b: [0.9, 0.9, 0.5]}
  - {name: top_noise, type: noise, frequency: 24, octaves: 4, seed: 47, resolution: [1024, 1024], color_a: [0.35, 0.1, 0.4], color_b: [0.95, 0.8, 0.7]}
materials:
  - {name: ground, type: diffuse, base_color_texture: ground_noise}
  - {name: sphere, type: diffuse, base_color_texture: sphere_noise}
  - {name: box, type: diffuse, base_color_texture: box_noise}
  - {name: cylinder, type: diffuse, base_color_texture: cylinder_noise}
  - {name: top, type: diffuse, base_color_texture: top_noise}
objects:
  - {name: ground, type: quad, center: [0, -1, 0], size: [6, 6], material: ground}
  - {name: sphere, type: sphere, center: [-0.45, -0.55, 0.1], radius: 0.45, material: sphere}
  - {name: box, type: box, size: [0.7, 0.7, 0.7], material: box,
     transform: [{rotate: {axis: [0, 1, 0], degrees: 25}}, {translate: [0.5, -0.65, -0.3]}]}
  - {name: cylinder, type: cylinder, center: [0.45, -0.6, 0.6], radius: 0.25, height: 0.8, material: cylinder}
  - {name: top, type: icosphere, center: [0, 0.35, -0.1], radius: 0.4, subdivisions: 4, material: top}
lights:
  - {name: key, type: point, position: [2, 3, 2.5], intensity: [14, 14, 14]}
environment:
  type: constant
  radiance: [0.6, 0.6, 0.6]
