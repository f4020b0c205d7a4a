#!/usr/bin/env bash
# The test suite on a fresh Debian 12 machine: install packages, build, and run every test
# except those labelled `slow` (ctest preset `release`). Extra arguments go to ctest
# (e.g. -L unit, -R Config). Run the slow tests with: ctest --preset slow
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/build.sh
ctest --preset release "$@"
