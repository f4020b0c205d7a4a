# A solid glass sphere (IOR 1.5) on a diffuse floor under a small area light: the focused
# caustic below the sphere is reachable only by light paths through two refractions.
name: glass_caustics
camera:
  position: [0, 1.6, 3.6]
  look_at: [0, 0.45, 0]
  fov: 40
materials:
  - {name: floor, type: diffuse, base_color: [0.7, 0.7, 0.7]}
  - {name: glass, type: dielectric, ior: 1.5}
  - {name: light, type: diffuse, base_color: [0.0, 0.0, 0.0], emission: [400, 400, 400]}
objects:
  - {name: floor, type: quad, center: [0, 0, 0], normal: [0, 1, 0], size: [8, 8], material: floor}
  - {name: sphere, type: sphere, center: [0, 0.5, 0], radius: 0.5, segments: 128, rings: 64, material: glass}
  - {name: lamp, type: disk, center: [0.3, 3.0, 0.2], normal: [0, -1, 0], radius: 0.05, material: light}
