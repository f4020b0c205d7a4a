# Albedo (textured base colour) of the benchmark object scene.
parent: base.yaml
scene: builtin:benchmark_object
output:
  name: albedo
film:
  resolution: [320, 320]
  filter: tent
integrator:
  type: albedo
