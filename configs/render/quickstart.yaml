# The quick-start render: the Cornell box with ambient occlusion. Runs in a few seconds on two
# cores and exercises the whole pipeline: scene loading, Embree, sampling, the film, outputs.
#   build/bin/nrlab render configs/render/quickstart.yaml
parent: base.yaml
scene: builtin:cornell_box
output:
  name: quickstart
sampler:
  spp: 32
integrator:
  type: ao
  samples: 4
