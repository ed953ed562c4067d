#!/usr/bin/env python3
"""Every sweep file shipped under sweeps/ expands and validates (`edac sweep --dry-run`) into
the number of runs its comment promises, with distinct run ids, and writes nothing.

Usage: sweep_files_test.py EDAC REPO WORK"""
import glob
import os
import re
import shutil
import subprocess
import sys

EXPECTED_RUNS = {
    "table1.yaml": 72,                # EDAC and SAC-N x 9 tasks x 4 seeds
    "corl-baselines.yaml": 72,        # CQL and BC x 9 tasks x 4 seeds
    "ablation-batch.yaml": 8,         # batch 256, 2048 x 4 seeds
    "ablation-num-critics.yaml": 20,  # N 2, 5, 10, 20, 50 x 4 seeds
    "ablation-reduction.yaml": 16,    # min, mean-4.2, median, exponential x 4 seeds
    "ablation-temperature.yaml": 12,  # learned, fixed, floored x 4 seeds
    "datasets.yaml": 20,              # 5 halfcheetah datasets x 4 seeds
    "first-real-sweep.yaml": 4,       # EDAC and SAC-N x seeds 0, 1
    "precision-bf16-vs-fp32.yaml": 4,  # fp32 and bf16 x seeds 0, 1
}


def main():
    edac, repo, work = sys.argv[1], sys.argv[2], sys.argv[3]
    shutil.rmtree(work, ignore_errors=True)
    os.makedirs(work)
    files = sorted(glob.glob(os.path.join(repo, "sweeps", "*.yaml")))
    names = {os.path.basename(f) for f in files}
    if names != set(EXPECTED_RUNS):
        print(f"FAIL: sweeps/ holds {sorted(names)}; this test expects {sorted(EXPECTED_RUNS)}")
        sys.exit(1)
    for f in files:
        target = os.path.join(work, os.path.basename(f))
        r = subprocess.run([edac, "sweep", f, "--dry-run", "--dir", target], stdout=subprocess.PIPE,
                           stderr=subprocess.STDOUT, text=True)
        ids = re.findall(r"^\s+\d+\s+(\S+)\s", r.stdout, re.M)
        want = EXPECTED_RUNS[os.path.basename(f)]
        if r.returncode != 0 or f"{want} runs into" not in r.stdout or len(ids) != want or len(set(ids)) != want:
            print(f"FAIL: {f}: expected {want} distinct runs, exit 0:\n{r.stdout}")
            sys.exit(1)
        if os.path.exists(target):
            print(f"FAIL: {f}: --dry-run wrote {target}")
            sys.exit(1)
        print(f"{os.path.basename(f)}: {want} runs")
    # The first real sweep is what the issue asks for: 500 000 updates, evaluated every 5000 with 10 episodes.
    text = open(os.path.join(repo, "sweeps", "first-real-sweep.yaml")).read()
    for line in ("num_epochs: 500", "num_updates_on_epoch: 1000", "eval_every: 5", "eval_episodes: 10",
                 "num_critics: 10", "train_seed: [0, 1]"):
        if line not in text:
            print("FAIL: first-real-sweep.yaml lacks " + line)
            sys.exit(1)
    print(f"ok: {len(files)} shipped sweep files expand and validate")


if __name__ == "__main__":
    main()
