#!/usr/bin/env bash
# Configures and builds semexp in build/ (Release). Extra arguments go to cmake's configure.
set -euo pipefail
cd "$(dirname "$0")/.."
# three.js for the offline viewer page, pinned by the lock file, bundled at build time.
[[ -d viewer-export/web/node_modules/three ]] || npm ci --prefix viewer-export/web --no-audit --no-fund --silent
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release "$@" >/dev/null
cmake --build build -j"$(nproc)"
