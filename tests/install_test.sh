#!/usr/bin/env bash
# cmake --install into a temporary prefix, then use the install as an outsider would:
#  1. an outside CMake project, find_package(edac) + edac::policy, loads the installed
#     hopper expert policy and prints an action; its binary must not need MuJoCo, HDF5 or
#     yaml-cpp (ldd);
#  2. the installed edac runs the main job's steps at small sizes from an empty directory:
#     collect with the default (installed) behaviour policy, train, eval.
# Everything lives in one temporary folder, removed on exit.
#   install_test.sh CMAKE BUILD_DIR SOURCE_DIR CXX_COMPILER GENERATOR SANITIZE(0|1)
set -euo pipefail
cmake_bin=$1 build=$2 source=$3 cxx=$4 generator=$5 sanitize=$6
unset EDAC_DATA_DIR
tmp=$(mktemp -d "${TMPDIR:-/tmp}/edac_install_test.XXXXXX")
trap 'rm -rf "$tmp"' EXIT
prefix=$tmp/prefix
fail() { echo "FAIL: $*" >&2; exit 1; }

echo "== cmake --install $build --prefix $prefix"
"$cmake_bin" --install "$build" --prefix "$prefix" > "$tmp/install.log" || { cat "$tmp/install.log"; fail "install"; }
for f in bin/edac include/edac/policy.h include/edac/version.h share/edac/policies/README.md; do
  [ -f "$prefix/$f" ] || fail "$f is not installed"
done
for env in halfcheetah hopper walker2d; do
  for kind in medium expert; do
    cmp -s "$source/policies/$env/$kind.safetensors" "$prefix/share/edac/policies/$env/$kind.safetensors" ||
      fail "share/edac/policies/$env/$kind.safetensors is missing or differs from the source tree's"
  done
done
config=$(find "$prefix" -name edacConfig.cmake)
[ -n "$config" ] || fail "no edacConfig.cmake installed"
[ -n "$(find "$prefix" -name edacConfigVersion.cmake)" ] || fail "no edacConfigVersion.cmake installed"
[ -n "$(find "$prefix" -name 'libedac_policy.*')" ] || fail "no libedac_policy installed"
if grep -Eil 'hdf5|mujoco|yaml' "$(dirname "$config")"/*.cmake; then
  fail "the exported package mentions HDF5, MuJoCo or yaml-cpp"
fi

echo "== an outside project on find_package(edac)"
mkdir -p "$tmp/outside"
cat > "$tmp/outside/CMakeLists.txt" <<'CMAKE'
cmake_minimum_required(VERSION 3.25)
project(outside LANGUAGES CXX)
# No CMAKE_CXX_STANDARD: linking edac::policy must bring the C++20 its header needs.
find_package(edac 0.1 REQUIRED)
add_executable(act main.cpp)
target_link_libraries(act PRIVATE edac::policy)
target_compile_definitions(act PRIVATE POLICIES_DIR="${edac_POLICIES_DIR}")
CMAKE
cat > "$tmp/outside/main.cpp" <<'CPP'
#include <edac/policy.h>

#include <cstdio>
#include <exception>
#include <string>
#include <vector>

int main(int argc, char** argv) {
  try {
    const std::string path = argc > 1 ? argv[1] : POLICIES_DIR "/hopper/expert.safetensors";
    const edac::Policy policy = edac::Policy::load(path);
    std::vector<float> obs(policy.observation_dim(), 0.1f);
    const std::vector<float> action = policy.act(obs);
    std::printf("edac %s env %s obs %d act %d action", EDAC_VERSION_STRING, policy.metadata().at("env").c_str(),
                policy.observation_dim(), policy.action_dim());
    for (float a : action) std::printf(" %.6f", a);
    std::printf("\n");
  } catch (const std::exception& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 1;
  }
  return 0;
}
CPP
configure=(-S "$tmp/outside" -B "$tmp/outside/build" -G "$generator" -DCMAKE_BUILD_TYPE=Release
           -DCMAKE_CXX_COMPILER="$cxx" -DCMAKE_PREFIX_PATH="$prefix")
# A sanitizer build's archive needs the sanitizer runtimes at link time.
[ "$sanitize" = 1 ] && configure+=(-DCMAKE_EXE_LINKER_FLAGS=-fsanitize=address,undefined)
"$cmake_bin" "${configure[@]}" > "$tmp/configure.log" 2>&1 || { cat "$tmp/configure.log"; fail "configure"; }
"$cmake_bin" --build "$tmp/outside/build" > "$tmp/build.log" 2>&1 || { cat "$tmp/build.log"; fail "build"; }
act=$tmp/outside/build/act
out=$("$act" "$prefix/share/edac/policies/hopper/expert.safetensors")
echo "$out"
[[ "$out" =~ ^edac\ [0-9.]+\ env\ hopper\ obs\ 11\ act\ 3\ action(\ -?[01]\.[0-9]{6}){3}$ ]] ||
  fail "unexpected output of the outside binary"
[ "$("$act")" = "$out" ] || fail "edac_POLICIES_DIR does not lead to the same policy"
echo "== ldd $act"
ldd "$act" | tee "$tmp/ldd.txt"
if grep -Ei 'libhdf5|libyaml-cpp|libmujoco' "$tmp/ldd.txt"; then
  fail "the outside binary needs HDF5, yaml-cpp or MuJoCo"
fi

echo "== the installed edac from an empty directory"
mkdir "$tmp/work"
cd "$tmp/work"
edac=$prefix/bin/edac
"$edac" collect dataset hopper medium --size 3000 --out d.hdf5
"$edac" train --preset edac/hopper-medium --dataset d.hdf5 --num_critics 2 --num_epochs 1 \
  --num_updates_on_epoch 20 --eval_episodes 1 --batch_size 32 --run_dir r --threads 1
"$edac" eval r --episodes 1
echo "PASS"
