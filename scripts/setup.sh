#!/usr/bin/env bash
# Installs the Debian packages hexconform needs (when missing) and builds it into build/.
# Used by run.sh and test.sh; safe to run again. Usage: scripts/setup.sh [BUILD_DIR] [cmake args...]
set -euo pipefail
cd "$(dirname "$0")/.."

PACKAGES=(
  build-essential cmake ninja-build pkg-config
  libcgal-dev libgmp-dev libmpfr-dev libboost-dev   # surface preparation
  libtet1.5-dev tetgen                               # tetrahedralization (and the peer in benchmarks)
  libeigen3-dev libcli11-dev nlohmann-json3-dev libfmt-dev libtbb-dev zlib1g-dev  # zlib: compressed .vtu input
  libgtest-dev libgmock-dev libbenchmark-dev
  libglfw3-dev libgl-dev libgl1-mesa-dri xvfb xauth zlib1g-dev  # viewer (PNG via zlib) and its headless tests
  python3 python3-meshio python3-numpy python3-matplotlib  # outside reader in tests, plots
  gmsh calculix-ccx                                  # outside reader/peer, FE solver
  clang libclang-rt-14-dev                           # fuzzers
)

missing=()
for p in "${PACKAGES[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "== installing: ${missing[*]}"
  SUDO=""
  [ "$(id -u)" -ne 0 ] && SUDO="sudo"
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
fi

BUILD_DIR=${1:-build}
shift || true
cmake -S . -B "$BUILD_DIR" -G Ninja -DCMAKE_BUILD_TYPE=Release "$@" >/dev/null
cmake --build "$BUILD_DIR" -j "$(nproc)"
