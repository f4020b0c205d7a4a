# The Cornell box with its standard measured geometry (Cornell University Program of Computer
# Graphics, "Cornell Box Data"), converted from millimetres to metres. Diffuse walls; the
# area light sits 0.1 mm below the ceiling so the two never coincide.
name: cornell_box
camera:
  position: [0.278, 0.273, -0.800]
  look_at: [0.278, 0.273, 0.0]
  up: [0, 1, 0]
  fov: 39.3077          # 35 mm lens on a 25 mm film
materials:
  - {name: white, type: diffuse, base_color: [0.725, 0.71, 0.68]}
  - {name: red, type: diffuse, base_color: [0.63, 0.065, 0.05]}
  - {name: green, type: diffuse, base_color: [0.14, 0.45, 0.091]}
  - {name: light, type: diffuse, base_color: [0.78, 0.78, 0.78], emission: [17, 12, 4]}
objects:
  - name: floor
    type: polygon
    vertices: [[0.5528, 0, 0], [0, 0, 0], [0, 0, 0.5592], [0.5496, 0, 0.5592]]
    material: white
  - name: ceiling
    type: polygon
    vertices: [[0.556, 0.5488, 0], [0.556, 0.5488, 0.5592], [0, 0.5488, 0.5592], [0, 0.5488, 0]]
    material: white
  - name: back_wall
    type: polygon
    vertices: [[0.5496, 0, 0.5592], [0, 0, 0.5592], [0, 0.5488, 0.5592], [0.556, 0.5488, 0.5592]]
    material: white
  - name: green_wall
    type: polygon
    vertices: [[0, 0, 0.5592], [0, 0, 0], [0, 0.5488, 0], [0, 0.5488, 0.5592]]
    material: green
  - name: red_wall
    type: polygon
    vertices: [[0.5528, 0, 0], [0.5496, 0, 0.5592], [0.556, 0.5488, 0.5592], [0.556, 0.5488, 0]]
    material: red
  - name: light
    type: polygon
    vertices: [[0.343, 0.5487, 0.227], [0.343, 0.5487, 0.332], [0.213, 0.5487, 0.332], [0.213, 0.5487, 0.227]]
    material: light
  # Short block: top and four sides.
  - {name: short_top, type: polygon, material: white,
     vertices: [[0.130, 0.165, 0.065], [0.082, 0.165, 0.225], [0.240, 0.165, 0.272], [0.290, 0.165, 0.114]]}
  - {name: short_side_1, type: polygon, material: white,
     vertices: [[0.290, 0, 0.114], [0.290, 0.165, 0.114], [0.240, 0.165, 0.272], [0.240, 0, 0.272]]}
  - {name: short_side_2, type: polygon, material: white,
     vertices: [[0.130, 0, 0.065], [0.130, 0.165, 0.065], [0.290, 0.165, 0.114], [0.290, 0, 0.114]]}
  - {name: short_side_3, type: polygon, material: white,
     vertices: [[0.082, 0, 0.225], [0.082, 0.165, 0.225], [0.130, 0.165, 0.065], [0.130, 0, 0.065]]}
  - {name: short_side_4, type: polygon, material: white,
     vertices: [[0.240, 0, 0.272], [0.240, 0.165, 0.272], [0.082, 0.165, 0.225], [0.082, 0, 0.225]]}
  # Tall block: top and four sides.
  - {name: tall_top, type: polygon, material: white,
     vertices: [[0.423, 0.330, 0.247], [0.265, 0.330, 0.296], [0.314, 0.330, 0.456], [0.472, 0.330, 0.406]]}
  - {name: tall_side_1, type: polygon, material: white,
     vertices: [[0.423, 0, 0.247], [0.423, 0.330, 0.247], [0.472, 0.330, 0.406], [0.472, 0, 0.406]]}
  - {name: tall_side_2, type: polygon, material: white,
     vertices: [[0.472, 0, 0.406], [0.472, 0.330, 0.406], [0.314, 0.330, 0.456], [0.314, 0, 0.456]]}
  - {name: tall_side_3, type: polygon, material: white,
     vertices: [[0.314, 0, 0.456], [0.314, 0.330, 0.456], [0.265, 0.330, 0.296], [0.265, 0, 0.296]]}
  - {name: tall_side_4, type: polygon, material: white,
     vertices: [[0.265, 0, 0.296], [0.265, 0.330, 0.296], [0.423, 0.330, 0.247], [0.423, 0, 0.247]]}
