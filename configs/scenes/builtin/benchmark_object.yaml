# Benchmark object for multi-view datasets: four objects inside the box [-1, 1]^3, textured
# from low to high spatial frequency (checker 4, grid 16, stripes 32, noise with base
# frequency 16 and 5 octaves), lit by a point light and a neutral grey environment that is
# also the background.
name: benchmark_object
camera:
  position: [0, 0.8, 3.5]
  look_at: [0, 0, 0]
  fov: 40
textures:
  - {name: checker_low, type: checker, frequency: 4, resolution: [512, 512], color_a: [0.9, 0.85, 0.8], color_b: [0.15, 0.2, 0.5]}
  - {name: grid_mid, type: grid, frequency: 16, line_width: 0.12, resolution: [1024, 1024], color_a: [0.85, 0.8, 0.3], color_b: [0.1, 0.1, 0.1]}
  - {name: stripes_high, type: stripes, frequency: 32, angle: 30, resolution: [1024, 1024], color_a: [0.8, 0.2, 0.15], color_b: [0.95, 0.95, 0.9]}
  - {name: noise_high, type: noise, frequency: 16, octaves: 5, seed: 7, resolution: [1024, 1024], color_a: [0.1, 0.35, 0.1], color_b: [0.9, 0.9, 0.6]}
materials:
  - {name: checker, type: diffuse, base_color_texture: checker_low}
  - {name: grid, type: pbr, base_color_texture: grid_mid, roughness: 0.4}
  - {name: stripes, type: diffuse, base_color_texture: stripes_high}
  - {name: noise, type: diffuse, base_color_texture: noise_high}
objects:
  - {name: sphere, type: sphere, center: [-0.45, -0.5, 0.1], radius: 0.45, material: checker}
  - {name: box, type: box, size: [0.7, 0.7, 0.7], material: grid,
     transform: [{rotate: {axis: [0, 1, 0], degrees: 25}}, {translate: [0.5, -0.6, -0.3]}]}
  - {name: cylinder, type: cylinder, center: [0.45, -0.55, 0.6], radius: 0.25, height: 0.8, material: stripes}
  - {name: top, type: icosphere, center: [0, 0.35, -0.1], radius: 0.4, subdivisions: 4, material: noise}
lights:
  - {name: key, type: point, position: [2, 3, 2.5], intensity: [12, 12, 12]}
environment:
  type: constant
  radiance: [0.5, 0.5, 0.5]
