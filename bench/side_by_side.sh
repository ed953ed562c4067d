#!/usr/bin/env bash
# Runs `edac bench update` and bench/torch_update.py on the same configurations in one run
# and prints the ratio. PyTorch is run under several BLAS set-ups (its OpenMP threads against
# OpenBLAS's own, OpenBLAS kernel selection) and its fastest is kept, so the ratio is a
# lower bound. Needs Debian's python3-torch and libopenblas0-pthread (scripts/setup.sh --with-torch).
#
# Usage: bench/side_by_side.sh [SECONDS] [CONFIG...]   CONFIG = N:ETA:BATCH (default: the issue's five)
# OPENBLAS_CORETYPE is changed here for the PyTorch processes only, to give PyTorch its best
# kernels; edac never reads it and the tests never change it.
set -euo pipefail
cd "$(dirname "$0")/.."
seconds=${1:-10}
shift || true
configs=("$@")
[ ${#configs[@]} -gt 0 ] || configs=(10:1:256 10:0:256 50:0:256 10:1:2048 50:1:256)
edac=${EDAC:-build/edac}
py=/usr/bin/python3
[ -x "$edac" ] || { echo "side_by_side: $edac not built (run scripts/setup.sh)" >&2; exit 1; }
$py -c "import torch" 2>/dev/null || { echo "side_by_side: python3-torch is not installed (scripts/setup.sh --with-torch)" >&2; exit 1; }

field() { $py -c "import json,sys; print(json.loads(sys.stdin.read())['$1'])"; }
printf "%-6s %-5s %-6s %12s %12s %8s  %s\n" N eta batch "edac upd/s" "torch upd/s" ratio "fastest PyTorch set-up"
for cfg in "${configs[@]}"; do
  IFS=: read -r n eta batch <<<"$cfg"
  args=(--num-critics "$n" --eta "$eta" --batch "$batch" --seconds "$seconds" --json)
  ours=$("$edac" bench update "${args[@]}" | field updates_per_s)
  best=0
  best_setup=""
  for setup in "OPENBLAS_NUM_THREADS=1|2" "OPENBLAS_NUM_THREADS=1 OPENBLAS_CORETYPE=SkylakeX|2" \
               "OPENBLAS_NUM_THREADS=2 OPENBLAS_CORETYPE=SkylakeX|1" "|2"; do
    envs=${setup%|*}
    threads=${setup#*|}
    t=$(env $envs $py bench/torch_update.py "${args[@]}" --threads "$threads" | field updates_per_s)
    if $py -c "import sys; sys.exit(0 if $t > $best else 1)"; then best=$t; best_setup="$envs torch threads $threads"; fi
  done
  ratio=$($py -c "print(f'{$ours / $best:.2f}')")
  printf "%-6s %-5s %-6s %12.2f %12.2f %7sx  %s\n" "$n" "$eta" "$batch" "$ours" "$best" "$ratio" "$best_setup"
done
