#!/usr/bin/env bash
# Installs every Debian package edac's build and tests need (idempotent, apt-get only), then
# configures and builds. Run as root on Debian 12, or with sudo.
#   scripts/setup.sh                 release build in build/
#   scripts/setup.sh --with-torch    also Debian's PyTorch and OpenBLAS, for bench/side_by_side.sh
#   scripts/setup.sh --no-build      packages only
set -euo pipefail
cd "$(dirname "$0")/.."

with_torch=0
build=1
for arg in "$@"; do
  case "$arg" in
    --with-torch) with_torch=1 ;;
    --no-build) build=0 ;;
    *) echo "setup.sh: unknown option '$arg' (known: --with-torch, --no-build)" >&2; exit 2 ;;
  esac
done

packages=(
  build-essential cmake ninja-build pkg-config
  libgtest-dev libgmock-dev
  libdnnl-dev            # oneDNN: the GEMM provider
  libmujoco-dev          # MuJoCo 2.2.2: the environments
  libqhull-dev           # named by libmujoco-dev's CMake package
  libhdf5-dev            # D4RL's file format
  python3-h5py           # tests check that h5py reads our files
  libcli11-dev nlohmann-json3-dev libyaml-cpp-dev
)
[ "$with_torch" = 1 ] && packages+=(python3-torch python3-numpy libopenblas0-pthread)

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  sudo_cmd=""
  [ "$(id -u)" = 0 ] || sudo_cmd="sudo"
  echo "setup.sh: installing ${missing[*]}"
  $sudo_cmd apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $sudo_cmd apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi

if [ "$build" = 1 ]; then
  cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release
  cmake --build build
fi
