# An example scene file showing every kind of object, material and light a scene file can
# have (each key is documented in configs/README.md). Render it with
#   build/bin/nrlab render configs/render/quickstart.yaml scene=configs/scenes/example.yaml
name: example
camera:
  type: perspective
  position: [0, 1.5, 5]
  look_at: [0, 0.5, 0]
  up: [0, 1, 0]
  fov: 40
textures:
  - {name: tiles, type: checker, frequency: 10, resolution: [512, 512], color_a: [0.8, 0.8, 0.8], color_b: [0.2, 0.2, 0.2]}
materials:
  - {name: floor, type: diffuse, base_color_texture: tiles}
  - {name: gold, type: conductor, preset: gold, roughness: 0.15}
  - {name: glass, type: dielectric, ior: 1.5}
  - {name: plastic, type: pbr, base_color: [0.1, 0.4, 0.8], roughness: 0.3}
  - {name: shiny, type: blinn_phong, base_color: [0.6, 0.2, 0.1], specular: [0.4, 0.4, 0.4], exponent: 100}
  - {name: lamp, type: diffuse, base_color: [0, 0, 0], emission: [1, 0.9, 0.8], emission_strength: 20, double_sided: false}
objects:
  - {name: floor, type: quad, size: [8, 8], material: floor}
  - {name: ball, type: sphere, center: [-1.2, 0.5, 0], radius: 0.5, material: gold}
  - {name: ball_copy, type: instance, of: ball, transform: {translate: [0, 0, -1.5]}}
  - {name: gem, type: icosphere, center: [0, 0.4, 0.8], radius: 0.4, subdivisions: 3, material: glass}
  - {name: crate, type: box, size: [0.8, 0.8, 0.8], material: plastic,
     transform: {rotate: {axis: [0, 1, 0], degrees: 20}, translate: [1.2, 0.4, 0]}}
  - {name: pillar, type: cylinder, center: [0, 0.75, -1.2], radius: 0.2, height: 1.5, material: shiny}
  - {name: coaster, type: disk, center: [1.2, 0.001, 1.2], normal: [0, 1, 0], radius: 0.3, segments: 48, material: shiny}
  - {name: sign, type: polygon, material: plastic, vertices: [[-2, 0, -2], [-1, 0, -2], [-1.5, 1, -2]]}
  - {name: panel, type: quad, center: [0, 3, 0], normal: [0, -1, 0], size: [1, 1], material: lamp}
lights:
  - {name: sun, type: directional, direction: [-0.3, -1, -0.2], irradiance: [2, 2, 1.8]}
  - {name: bulb, type: point, position: [2, 2, 2], power: 50, color: [1, 0.8, 0.6]}
  - {name: spot, type: spot, position: [-2, 3, 2], look_at: [0, 0, 0], intensity: [20, 20, 20], inner_angle: 15, outer_angle: 25}
environment:
  type: constant
  radiance: [0.05, 0.06, 0.08]
