#!/usr/bin/python3
"""The table of docs/d4rl-comparison.md: each of our 18 datasets beside D4RL's v2 file of the
same env and kind, as published (data/d4rl-v2-datasets.json, with sources), through
`edac dataset info --compare-d4rl --json`.

    scripts/compare_d4rl.py DATA_DIR [--out docs/d4rl-comparison.md] [--keep-missing]

DATA_DIR holds the files as `edac train` looks them up (<env>-<kind>.hdf5 or D4RL's
<env>_<kind>-v2.hdf5); a dataset not made yet gets a row saying so. --out replaces only the
table of an existing file, so the text written around it stays. --keep-missing keeps that
table's row for a dataset DATA_DIR lacks: the replay kinds can only be made again by re-running
their `collect train` run, and a row measured from a file made earlier stays true of it.
"""
import argparse
import json
import os
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
EDAC = os.path.join(ROOT, "build", "edac")
ENVS = ["halfcheetah", "hopper", "walker2d"]
KINDS = ["random", "medium", "expert", "medium-expert", "medium-replay", "full-replay"]


def find(data_dir, env, kind):
    for name in (f"{env}-{kind}.hdf5", f"{env}_{kind.replace('-', '_')}-v2.hdf5", f"{env}-{kind}-v2.hdf5"):
        path = os.path.join(data_dir, name)
        if os.path.exists(path):
            return path
    return None


def cell(ours, theirs, digits):
    def shown(v):
        return "–" if v is None else (f"{v:,.{digits}f}" if digits else f"{v:,.0f}")
    return f"{shown(ours)} / {shown(theirs)}"


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("data_dir")
    parser.add_argument("--out")
    parser.add_argument("--keep-missing", action="store_true")
    args = parser.parse_args()
    if args.keep_missing and not (args.out and os.path.exists(args.out)):
        sys.exit("compare_d4rl.py: --keep-missing needs an existing --out file to keep rows from")
    before = []
    if args.out and os.path.exists(args.out):
        with open(args.out) as f:
            before = f.read().splitlines()
    lines = ["| dataset | rows | episodes | mean length | terminal share | mean return | min / max return "
             "| normalised |", "|---|---|---|---|---|---|---|---|"]
    for env in ENVS:
        for kind in KINDS:
            name = f"{env}-{kind}-v2"
            path = find(args.data_dir, env, kind)
            if not path:
                kept = [line for line in before if line.startswith(f"| {name} |")] if args.keep_missing else []
                if kept and "(not made yet)" not in kept[0]:
                    lines.append(kept[0])
                else:
                    lines.append(f"| {name} | (not made yet) ||||||| ")
                continue
            info = json.loads(subprocess.run([EDAC, "dataset", "info", path, "--json"], check=True,
                                             capture_output=True, text=True).stdout)
            d4rl = info.get("d4rl", {})
            ours, theirs = d4rl.get("this_file", {}), d4rl.get("published", {})
            get = lambda field: (ours.get(field), theirs.get(field))  # noqa: E731
            share = lambda v: None if v is None else 100 * v  # noqa: E731
            lines.append(
                f"| {name} | {cell(*get('rows'), 0)} | {cell(*get('episodes'), 0)} "
                f"| {cell(*get('mean_episode_length'), 1)} "
                f"| {cell(share(ours.get('terminal_share')), share(theirs.get('terminal_share')), 2)} % "
                f"| {cell(*get('mean_return'), 1)} "
                f"| {cell(ours.get('min_return'), theirs.get('min_return'), 1)} · "
                f"{cell(ours.get('max_return'), theirs.get('max_return'), 1)} "
                f"| {cell(*get('normalized_score'), 1)} |")
    table = "\n".join(lines) + "\n"
    if args.out:
        start = next((i for i, line in enumerate(before) if line.startswith("| dataset |")), None)
        if start is None:
            text = ("# Our datasets beside D4RL's\n\n"
                    "Each cell is ours / D4RL's v2 file as published (`data/d4rl-v2-datasets.json`, where every "
                    "number names its source; – where none gives it). Episodes: every terminal or timeout ends "
                    "one, a partial last one counted. Written by `scripts/compare_d4rl.py`; "
                    "`edac dataset info FILE --compare-d4rl` shows one file with its sources.\n\n" + table)
        else:
            end = start
            while end < len(before) and before[end].startswith("|"):
                end += 1
            text = "\n".join(before[:start]) + "\n" + table + "".join(line + "\n" for line in before[end:])
        with open(args.out, "w") as f:
            f.write(text)
    sys.stdout.write(table)


if __name__ == "__main__":
    main()
