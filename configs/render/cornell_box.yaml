# The Cornell box path-traced to convergence: the ground-truth reference image.
#   build/bin/nrlab render configs/render/cornell_box.yaml
# (512 x 512, 1024 spp: a few minutes on two cores; sampler.spp=64 for a quick look.)
parent: base.yaml
scene: builtin:cornell_box
output:
  name: cornell_box
film:
  resolution: [512, 512]
  filter: gaussian
sampler:
  spp: 1024
integrator:
  type: path
  max_depth: 16
render:
  aovs: [albedo, normal, depth]
