#!/usr/bin/env bash
# Installs everything semexp needs on Debian 12, by package name. Idempotent: packages already
# present are left as they are. Usage: scripts/install-deps.sh [--build-only]
set -euo pipefail

build_pkgs=(
  build-essential cmake pkg-config ccache clang clang-format libclang-rt-14-dev
  libeigen3-dev libopencv-core-dev libopencv-imgproc-dev libopencv-imgcodecs-dev
  libompl-dev libboost-filesystem-dev libboost-serialization-dev liboctomap-dev
  libassimp-dev libcgal-dev libgmp-dev libmpfr-dev libembree-dev
  libzstd-dev liblz4-dev zlib1g-dev libprotobuf-dev protobuf-compiler
  libyaml-cpp-dev libcli11-dev nlohmann-json3-dev libgtest-dev libgmock-dev libbenchmark-dev
  nodejs npm
)
# Tools nobody here wrote that the tests check semexp against.
check_pkgs=(
  python3 python3-numpy python3-open3d cloudcompare f3d xvfb xauth chromium
)

pkgs=("${build_pkgs[@]}")
if [[ "${1:-}" != "--build-only" ]]; then
  pkgs+=("${check_pkgs[@]}")
fi

missing=()
for p in "${pkgs[@]}"; do
  # node may come from elsewhere than Debian's nodejs; npm likewise.
  if [[ "$p" == nodejs ]] && command -v node >/dev/null; then continue; fi
  if [[ "$p" == npm ]] && command -v npm >/dev/null; then continue; fi
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done

if ((${#missing[@]})); then
  SUDO=""
  if [[ $(id -u) -ne 0 ]]; then SUDO="sudo"; fi
  echo "install-deps: installing ${missing[*]}"
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
else
  echo "install-deps: all ${#pkgs[@]} packages present"
fi
