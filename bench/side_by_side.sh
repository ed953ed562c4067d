#!/usr/bin/env bash
# Runs `edac bench update` (fp32 and bf16) and bench/torch_update.py on the same configurations in
# one run and prints the ratios. PyTorch runs under every BLAS set-up below (Debian's pthread and
# OpenMP builds of OpenBLAS, each with its own kernel choice or SkylakeX kernels, PyTorch's threads
# against OpenBLAS's), and its fastest is kept, so each ratio is against PyTorch at its best here.
# Needs Debian's python3-torch, libopenblas0-pthread and libopenblas0-openmp
# (scripts/setup.sh --with-torch).
#
# Usage: bench/side_by_side.sh [SECONDS] [CONFIG...]
#   CONFIG = N:ETA:BATCH (SAC-N for eta 0, else EDAC) or cql:BATCH; default: the five ensemble
#   configurations of docs/performance.md and CQL at batch 256.
# OPENBLAS_CORETYPE is changed (or unset) here for the PyTorch processes only, to give PyTorch
# its best kernels; edac never reads it and the tests never change it.
set -euo pipefail
cd "$(dirname "$0")/.."
seconds=${1:-10}
shift || true
configs=("$@")
[ ${#configs[@]} -gt 0 ] || configs=(10:1:256 10:0:256 50:0:256 10:1:2048 50:1:256 cql:256)
edac=${EDAC:-build/edac}
py=/usr/bin/python3
lib=/usr/lib/x86_64-linux-gnu
[ -x "$edac" ] || { echo "side_by_side: $edac not built (run scripts/setup.sh)" >&2; exit 1; }
$py -c "import torch" 2>/dev/null || { echo "side_by_side: python3-torch is not installed (scripts/setup.sh --with-torch)" >&2; exit 1; }

# PyTorch set-ups: BLAS build | OpenBLAS kernels | BLAS threads | PyTorch threads.
setups=()
for build in pthread openmp; do
  [ -e "$lib/openblas-$build/libblas.so.3" ] || { echo "side_by_side: libopenblas0-$build is not installed (scripts/setup.sh --with-torch)" >&2; exit 1; }
  for kernels in own SkylakeX; do
    setups+=("$build|$kernels|1|2" "$build|$kernels|2|1")
  done
done

field() { $py -c "import json,sys; print(json.loads(sys.stdin.read())['$1'])"; }
gemm_peak() {  # the GEMM peak of edac's kernels on all cores, one 256^3 GEMM per thread
  "$edac" bench gemm --precision "$1" --seconds 3 --json | $py -c "import json,sys; print(f\"{json.load(sys.stdin)['gflops_per_s']:.0f}\")"
}
printf "%-10s %6s %12s %12s %12s %9s %9s  %s\n" config batch "edac fp32" "edac bf16" "torch best" "fp32/pt" "bf16/pt" \
  "fastest PyTorch set-up"
for cfg in "${configs[@]}"; do
  IFS=: read -r a b c <<<"$cfg"
  if [ "$a" = cql ]; then
    name=cql batch=$b
    ours_args=(--algorithm cql --batch "$batch")
    torch_args=(--algorithm cql --batch "$batch")
  else
    name="N=$a,eta=$b" batch=$c
    ours_args=(--num-critics "$a" --eta "$b" --batch "$batch")
    torch_args=("${ours_args[@]}")
  fi
  fp32=$("$edac" bench update "${ours_args[@]}" --seconds "$seconds" --json | field updates_per_s)
  bf16=$("$edac" bench update "${ours_args[@]}" --precision bf16 --seconds "$seconds" --json 2>/dev/null | field updates_per_s || echo 0)
  best=0
  best_setup=""
  for setup in "${setups[@]}"; do
    IFS='|' read -r build kernels blas_threads torch_threads <<<"$setup"
    envs=(LD_LIBRARY_PATH="$lib/openblas-$build" OPENBLAS_NUM_THREADS="$blas_threads" OMP_NUM_THREADS="$blas_threads")
    if [ "$kernels" = own ]; then unset_core=(-u OPENBLAS_CORETYPE); else unset_core=(); envs+=(OPENBLAS_CORETYPE="$kernels"); fi
    t=$(env "${unset_core[@]}" "${envs[@]}" $py bench/torch_update.py "${torch_args[@]}" --seconds "$seconds" \
          --threads "$torch_threads" --json | field updates_per_s)
    if $py -c "import sys; sys.exit(0 if $t > $best else 1)"; then
      best=$t
      best_setup="$build OpenBLAS, $kernels kernels, BLAS threads $blas_threads, torch threads $torch_threads"
    fi
  done
  printf "%-10s %6s %12.2f %12.2f %12.2f %8.2fx %8.2fx  %s\n" "$name" "$batch" "$fp32" "$bf16" "$best" \
    "$($py -c "print($fp32 / $best)")" "$($py -c "print($bf16 / $best)")" "$best_setup"
done
echo "GEMM peak of edac's kernels, 256x256x256 on every core at once: fp32 $(gemm_peak fp32) GFLOP/s, bf16 $(gemm_peak bf16 2>/dev/null || echo n/a) GFLOP/s"
echo "(edac bench update --json gives each configuration's model GFLOP/s to hold against these)"
