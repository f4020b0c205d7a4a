#!/usr/bin/env bash
# Installs every Debian 12 package nrlab needs, skipping those already present.
# Idempotent: runs `apt-get update` and `apt-get install` only when something is missing.
# Usage: scripts/install-deps.sh [--with-optional]
#   --with-optional  also installs tools used by optional checks (embree-tools, Slurm).
set -euo pipefail

required=(
  build-essential cmake ninja-build ccache pkg-config git
  libtorch-dev libopenblas0-pthread
  libembree-dev libtbb-dev
  libeigen3-dev libtinygltf-dev
  libopenimageio-dev openimageio-tools
  libyaml-cpp-dev
  libopencv-dev colmap
  libgtest-dev libgmock-dev libbenchmark-dev
  python3 python3-numpy python3-matplotlib chromium
)
optional=(embree-tools slurmctld slurmd slurm-client munge)

packages=("${required[@]}")
if [[ "${1:-}" == "--with-optional" ]]; then
  packages+=("${optional[@]}")
elif [[ $# -gt 0 ]]; then
  echo "install-deps.sh: unknown argument '$1' (expected --with-optional)" >&2
  exit 2
fi

# A package counts as present only when dpkg reports it fully installed.
missing=()
for p in "${packages[@]}"; do
  status=$(dpkg-query -W -f='${db:Status-Status}' "$p" 2>/dev/null || true)
  [[ "$status" == "installed" ]] || missing+=("$p")
done

if [[ ${#missing[@]} -eq 0 ]]; then
  echo "install-deps.sh: all ${#packages[@]} packages present"
  exit 0
fi

echo "install-deps.sh: installing ${#missing[@]} missing package(s): ${missing[*]}"
sudo_cmd=()
if [[ $(id -u) -ne 0 ]]; then
  command -v sudo >/dev/null || { echo "install-deps.sh: not root and no sudo" >&2; exit 1; }
  sudo_cmd=(sudo)
fi
export DEBIAN_FRONTEND=noninteractive
"${sudo_cmd[@]}" apt-get update -q
"${sudo_cmd[@]}" apt-get install -y -q --no-install-recommends "${missing[@]}"
