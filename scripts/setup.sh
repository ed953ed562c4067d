#!/usr/bin/env bash
# Installs every Debian package edac's build and tests need (idempotent, apt-get only), then
# configures and builds. Run as root on Debian 12, or with sudo. Quiet: apt's and the build's
# output go to build/logs/, with one line each here (and the log's end if a step fails).
#   scripts/setup.sh                 release build of the edac command in build/
#   scripts/setup.sh --all           every target (the tests too): what scripts/test.sh builds,
#                                    and the Slurm packages of the Slurm test
#   scripts/setup.sh --slurm         also Slurm, munge, slurmdbd and MariaDB (scripts/slurm_cluster.sh,
#                                    edac sweep --backend slurm)
#   scripts/setup.sh --with-torch    also Debian's PyTorch and OpenBLAS, for bench/side_by_side.sh
#   scripts/setup.sh --no-build      packages only
set -euo pipefail
cd "$(dirname "$0")/.."

with_torch=0
with_slurm=0
build=1
target=edac
for arg in "$@"; do
  case "$arg" in
    --with-torch) with_torch=1 ;;
    --no-build) build=0 ;;
    --all) target=all; with_slurm=1 ;;
    --slurm) with_slurm=1 ;;
    *) echo "setup.sh: unknown option '$arg' (known: --all, --slurm, --with-torch, --no-build)" >&2; exit 2 ;;
  esac
done
mkdir -p build/logs

# Runs a step with its output in a log file; on failure shows the log's end and stops.
quietly() {
  local log="$1"; shift
  if ! "$@" > "$log" 2>&1; then
    echo "setup.sh: failed: $* (the end of $log:)" >&2
    tail -n 40 "$log" >&2
    exit 1
  fi
}

packages=(
  build-essential cmake ninja-build pkg-config
  libgtest-dev libgmock-dev
  libdnnl-dev            # oneDNN: the GEMM provider
  libmujoco-dev          # MuJoCo 2.2.2: the environments
  libqhull-dev           # named by libmujoco-dev's CMake package
  libhdf5-dev            # D4RL's file format
  python3-h5py           # tests check that h5py reads our files
  libcli11-dev nlohmann-json3-dev libyaml-cpp-dev
  pybind11-dev python3-dev python3-numpy python3-pytest   # the Python module edac and its tests
  libcpp-httplib-dev     # edac dashboard's HTTP server
  nodejs librsvg2-bin    # edac plot: the dashboard's figure code run by Node, PNG through rsvg-convert
  libegl-dev libegl-mesa0 libgl1-mesa-dri ffmpeg   # edac render: headless EGL (software GL), video encoding
)
# The tests of the dashboard's page: Chromium driven by Playwright (web/node_modules, npm ci).
if [ "$target" = all ]; then
  packages+=(chromium)
  packages+=(gdb)  # the fuzzer's hang reports: every thread's stack before the process is killed
  command -v npm > /dev/null || packages+=(npm)  # a Node.js from elsewhere brings its own npm
fi
[ "$with_torch" = 1 ] && packages+=(python3-torch python3-numpy libopenblas0-pthread libopenblas0-openmp)
# slurmdbd and MariaDB: the test cluster's job accounting (sacct), as real clusters keep it.
[ "$with_slurm" = 1 ] && packages+=(slurmctld slurmd slurm-client munge slurmdbd mariadb-server)

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  sudo_cmd=""
  [ "$(id -u)" = 0 ] || sudo_cmd="sudo"
  start=$SECONDS
  quietly build/logs/apt.log $sudo_cmd apt-get update
  quietly build/logs/apt.log $sudo_cmd env DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends "${missing[@]}"
  echo "setup.sh: installed ${#missing[@]} Debian packages in $((SECONDS - start)) s (log: build/logs/apt.log)"
else
  echo "setup.sh: every Debian package needed is installed"
fi

if [ "$target" = all ] && [ ! -d web/node_modules/playwright-core ]; then
  start=$SECONDS
  quietly build/logs/npm.log npm ci --prefix web --no-audit --no-fund
  echo "setup.sh: installed web/node_modules from web/package-lock.json in $((SECONDS - start)) s (log: build/logs/npm.log)"
fi

if [ "$build" = 1 ]; then
  # The same configuration as scripts/test.sh, so that the tests reuse this build.
  start=$SECONDS
  quietly build/logs/configure.log cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release -DEDAC_WERROR=ON
  quietly build/logs/build.log cmake --build build --target "$target"
  echo "setup.sh: built $([ "$target" = all ] && echo "every target" || echo "build/$target") in $((SECONDS - start)) s (log: build/logs/build.log)"
fi
