# Glossy and metallic objects: rough GGX conductors of increasing roughness, a mirror, a
# glossy plastic and a normalized Phong sphere on a diffuse floor, lit by a rectangular area
# light and a dim uniform sky.
name: glossy_metal
camera:
  position: [0, 1.4, 4.2]
  look_at: [0, 0.4, 0]
  fov: 38
materials:
  - {name: floor, type: diffuse, base_color: [0.5, 0.5, 0.5]}
  - {name: gold, type: conductor, preset: gold, roughness: 0.05}
  - {name: copper, type: conductor, preset: copper, roughness: 0.3}
  - {name: aluminium, type: conductor, preset: aluminium, roughness: 0.6}
  - {name: mirror, type: mirror, base_color: [0.95, 0.95, 0.95]}
  - {name: plastic, type: pbr, base_color: [0.8, 0.1, 0.1], metallic: 0, roughness: 0.25}
  - {name: phong, type: phong, base_color: [0.1, 0.3, 0.7], specular: [0.3, 0.3, 0.3], exponent: 64}
  - {name: light, type: diffuse, base_color: [0, 0, 0], emission: [30, 30, 30]}
objects:
  - {name: floor, type: quad, size: [10, 10], material: floor}
  - {name: gold_sphere, type: sphere, center: [-1.5, 0.4, 0], radius: 0.4, material: gold}
  - {name: copper_sphere, type: sphere, center: [-0.5, 0.4, 0], radius: 0.4, material: copper}
  - {name: aluminium_sphere, type: sphere, center: [0.5, 0.4, 0], radius: 0.4, material: aluminium}
  - {name: mirror_sphere, type: sphere, center: [1.5, 0.4, 0], radius: 0.4, material: mirror}
  - {name: plastic_box, type: box, size: [0.5, 0.5, 0.5], material: plastic,
     transform: {rotate: {axis: [0, 1, 0], degrees: 30}, translate: [-0.7, 0.25, 1.2]}}
  - {name: phong_cylinder, type: cylinder, center: [0.7, 0.3, 1.2], radius: 0.25, height: 0.6, material: phong}
  - {name: lamp, type: quad, center: [0, 3, 1], normal: [0, -1, 0], size: [1.5, 0.5], material: light}
environment:
  type: constant
  radiance: [0.1, 0.1, 0.12]
