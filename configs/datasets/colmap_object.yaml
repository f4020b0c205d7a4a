# The synthetic check of the photos -> COLMAP -> NeRF path: the built-in colmap_object scene
# (value noise on every surface, which SIFT matches) path-traced from 40 train, 4 val and 10
# test cameras on the upper hemisphere, 320 x 240, no alpha (COLMAP sees what a camera sees).
#   build/bin/nrlab dataset configs/datasets/colmap_object.yaml --out runs/datasets/colmap_object
#   build/bin/nrlab colmap runs/datasets/colmap_object/train --out runs/colmap/colmap_object
# Keys: configs/README.md ("Render configs" and "Dataset configs").
parent: ../render/base.yaml
scene: builtin:colmap_object
film:
  resolution: [320, 240]
  filter: gaussian
sampler:
  type: sobol
  spp: 64
integrator:
  type: path
  max_depth: 6
dataset:
  name: colmap_object
  splits: {train: 40, val: 4, test: 10}
  cameras:
    type: hemisphere
    radius: 4.0
    target: [0, -0.4, 0]
    min_elevation: 15
    max_elevation: 70
  fov_x: 50
  alpha: false
  background: [0.6, 0.6, 0.6]
  aovs: []
  exr: false
  noise_ceiling: false
