# The NeRF benchmark's ground truth: the built-in benchmark object path-traced from 100 train,
# 10 val and 20 test cameras on the upper hemisphere, 200 x 200, with coverage as alpha.
#   build/bin/nrlab dataset configs/datasets/benchmark_object.yaml
# Keys: configs/README.md ("Render configs" and "Dataset configs").
parent: ../render/base.yaml
scene: builtin:benchmark_object
film:
  resolution: [200, 200]
  filter: gaussian
sampler:
  type: sobol
  spp: 256
integrator:
  type: path
  max_depth: 8
dataset:
  name: benchmark_object
  splits: {train: 100, val: 10, test: 20}
  cameras:
    type: hemisphere
    radius: 4.0
    target: [0, 0, 0]
    min_elevation: 10
    max_elevation: 80
  fov_x: 40
  alpha: true
  background: [1, 1, 1]
  aovs: [depth, normal]
  noise_ceiling: true
