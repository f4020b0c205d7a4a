#!/usr/bin/env bash
# Installs missing Debian packages (scripts/install-deps.sh), configures with the `release`
# preset (Ninja, ccache when present) and builds everything into build/.
# NRLAB_SKIP_INSTALL=1 skips the package check.
set -euo pipefail
cd "$(dirname "$0")/.."
if [[ "${NRLAB_SKIP_INSTALL:-0}" != "1" ]]; then
  scripts/install-deps.sh
fi
if [[ ! -f build/build.ninja ]]; then
  cmake --preset release
fi
cmake --build --preset release
