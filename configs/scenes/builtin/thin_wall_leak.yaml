# Light-leak test: two closed rooms separated by a 2 mm wall that touches the floor, ceiling
# and side walls exactly. The only light is in the left room; the camera is in the right room
# looking at the wall. Every pixel must be black: any light is a leak through the wall or
# along its coplanar contact lines.
name: thin_wall_leak
camera:
  position: [1.8, 0, 0]
  look_at: [0, 0, 0]
  fov: 70
materials:
  - {name: white, type: diffuse, base_color: [0.8, 0.8, 0.8]}
  - {name: light, type: diffuse, base_color: [0.8, 0.8, 0.8], emission: [20, 20, 20]}
objects:
  # The outer shell seen from inside: a box with inward-facing normals.
  - {name: rooms, type: box, center: [0, 0, 0], size: [4, 2, 2], flip_normals: true, material: white}
  - {name: wall, type: box, center: [0, 0, 0], size: [0.002, 2, 2], material: white}
  - {name: lamp, type: quad, center: [-1, 0.999, 0], normal: [0, -1, 0], size: [0.5, 0.5], material: light}
