#!/usr/bin/env bash
# The main job end to end on a fresh Debian 12 machine: install packages, build, render the
# built-in default scene (configs/render/quickstart.yaml: the Cornell box with ambient
# occlusion) and print where the outputs are. Extra arguments go to `nrlab render`
# (e.g. sampler.spp=256 or --out DIR).
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/build.sh
build/bin/nrlab render configs/render/quickstart.yaml "$@"
