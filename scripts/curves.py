#!/usr/bin/env python3
"""Prints the learning curves of edac train run directories: normalised score at each
evaluation (every STEP updates), then CORL's "last" (final evaluation) and "best" (maximum).

  scripts/curves.py RUN_DIR... [--every 10000] [--markdown]

Arguments that are not directories (log files beside the runs) are passed over.
"""
import argparse
import json
import os
import sys


def load(run_dir):
    path = os.path.join(run_dir, "metrics.jsonl")
    if not os.path.exists(path):
        sys.exit(f"curves.py: {run_dir}: not an edac train run directory (no metrics.jsonl)")
    rows = []
    with open(path) as f:
        for number, line in enumerate(f, 1):
            line = line.strip()
            if line:
                try:
                    rows.append(json.loads(line))
                except json.JSONDecodeError as e:
                    sys.exit(f"curves.py: {path}:{number}: not JSON ({e.msg})")
    evals = [(r["updates"], r["normalized_score"]) for r in rows if "normalized_score" in r]
    wall = None
    timing = os.path.join(run_dir, "timing.jsonl")
    if os.path.exists(timing):
        with open(timing) as f:
            lines = [json.loads(l) for l in f if l.strip()]
        if lines:
            wall = lines[-1]["wall_s"]
    return evals, wall


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("runs", nargs="+")
    parser.add_argument("--every", type=int, default=10000, help="show evaluations at multiples of this many updates")
    parser.add_argument("--markdown", action="store_true")
    args = parser.parse_args()
    # Files beside the run directories (logs, as `runs/curves/*` gives) are passed over.
    curves = {run: load(run) for run in args.runs if os.path.isdir(run)}
    if not curves:
        sys.exit("curves.py: none of the arguments is a directory")
    points = sorted({u for evals, _ in curves.values() for u, _ in evals if u % args.every == 0})
    header = ["run", "updates", "wall h"] + [f"{p // 1000}k" for p in points] + ["last", "best"]
    out = []
    for run, (evals, wall) in curves.items():
        by_update = dict(evals)
        cells = [os.path.basename(os.path.normpath(run)), str(evals[-1][0] if evals else 0),
                 f"{wall / 3600:.2f}" if wall else "-"]
        cells += [f"{by_update[p]:.1f}" if p in by_update else "" for p in points]
        cells += [f"{evals[-1][1]:.1f}" if evals else "-", f"{max(s for _, s in evals):.1f}" if evals else "-"]
        out.append(cells)
    if args.markdown:
        print("| " + " | ".join(header) + " |")
        print("|" + "---|" * len(header))
        for cells in out:
            print("| " + " | ".join(cells) + " |")
    else:
        widths = [max(len(r[i]) for r in [header] + out) for i in range(len(header))]
        for cells in [header] + out:
            print("  ".join(c.rjust(w) for c, w in zip(cells, widths)))


if __name__ == "__main__":
    main()
