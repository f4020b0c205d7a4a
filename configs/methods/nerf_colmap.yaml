# NeRF on a dataset `nrlab colmap` wrote (COLMAP poses, normalized so that 90% of the sparse
# points lie in the unit sphere): the benchmark's model and budget with the box [-1, 1]^3.
#   build/bin/nrlab colmap PHOTOS --out runs/colmap/NAME
#   build/bin/nrlab train configs/methods/nerf_colmap.yaml data.path=runs/colmap/NAME
# The synthetic check (README, "Photos to a posed dataset"): the colmap_object renders through
# COLMAP with --reference, then this config on COLMAP's poses (data.path=DATASET) and on the true
# poses in the same frame (data.path=DATASET/reference), evaluated on the same true test views.
# Photos have no alpha: data.background is what rays that leave the box without stopping see
# (the grey environment of the colmap_object scene; set it for your own captures).
parent: nerf_benchmark.yaml
data:
  dataset: ""
  background: [0.6, 0.6, 0.6]
  random_background: false
  box: [-1, -1, -1, 1, 1, 1]
