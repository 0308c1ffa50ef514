#!/usr/bin/env bash
# Sets up a fresh Debian 12 machine and runs the demo: a semantic exploration of the bundled
# AWS small house, replay verified, metrics and exported meshes. Outputs go to out/demo.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh --build-only
bash scripts/build.sh -DSEMEXP_BUILD_TESTS=OFF -DSEMEXP_BUILD_BENCH=OFF
./build/semexp demo -o out/demo "$@"
