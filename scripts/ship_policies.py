#!/usr/bin/python3
"""Copies behaviour policies chosen by `edac collect select` (collect train's last step) from
`edac collect train` runs into policies/<env>/, records them in policies/policies.json and
writes policies/README.md from it: the commands, the steps, the data returns against D4RL's
files and the deterministic score, for every shipped policy.

    scripts/ship_policies.py RUN_DIR [RUN_DIR ...] [--kinds medium,expert]

Each run's medium.safetensors and expert.safetensors are the checkpoints whose data return
(actions sampled, as datasets are made) came nearest D4RL's v2 medium and expert files
(docs/datasets.md#choosing-the-behaviour-policies); selection.json holds the estimates.
`--kinds` ships only those kinds from these runs (an expert still training elsewhere, say);
every other shipped policy stays as it is, with its row. A policy shipped before the manifest
existed gets its row measured once: its data return over 100 sampled episodes (seed 2, as
collect select's final estimates use seed 1 + 1) and its deterministic score.
Training is deterministic on one kind of machine, so `edac collect train ENV --steps N --seed S`
followed by `edac collect select` rebuilds the same choice there.
"""
import argparse
import json
import os
import platform
import shutil
import subprocess

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
EDAC = os.path.join(ROOT, "build", "edac")
POLICIES = os.path.join(ROOT, "policies")
MANIFEST = os.path.join(POLICIES, "policies.json")
KINDS = ("medium", "expert")
TOLERANCE = {"medium": 2.0, "expert": 4.0}  # normalised points, as src/collect/select.cpp


def evaluate(policy, episodes, seed, stochastic):
    cmd = [EDAC, "eval", policy, "--episodes", str(episodes), "--seed", str(seed), "--json"]
    if stochastic:
        cmd.append("--stochastic")
    d = json.loads(subprocess.run(cmd, check=True, capture_output=True, text=True).stdout)
    return d["mean_return"], d["std_return"], d["normalized_score"]


def machine():
    """This machine's CPU, as the row's note on where the run is exactly reproducible."""
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    return f"{line.split(':', 1)[1].strip()}, {os.cpu_count()} cores"
    except OSError:
        pass
    return platform.processor() or "unknown"


def published_target(env, kind):
    with open(os.path.join(ROOT, "data", "d4rl-v2-datasets.json")) as f:
        d = json.load(f)
    ref = d["reference_scores"][env]
    mean = d["datasets"][f"{env}-{kind}-v2"]["mean_return"]
    return mean, 100 * (mean - ref["random"]) / (ref["expert"] - ref["random"]), ref


def read_metadata(path):
    with open(path, "rb") as f:
        n = int.from_bytes(f.read(8), "little")
        return json.loads(f.read(n)).get("__metadata__", {})


def entry_from_run(run, kind, seconds_note):
    with open(os.path.join(run, "collect.json")) as f:
        summary = json.load(f)
    with open(os.path.join(run, "selection.json")) as f:
        selection = json.load(f)
    c = selection[kind]
    return {"env": summary["env"], "kind": kind, "step": c["step"], "seed": summary["seed"],
            "run_steps": summary["steps"], "hours": summary["seconds"] / 3600, "machine": seconds_note,
            "precision": summary.get("precision", "fp32"),
            "data_return": c["data_return"], "data_episodes": c["episodes"],
            "data_normalized": c["normalized_score"], "target_return": c["target_return"],
            "target_normalized": c["target_normalized_score"], "within": c["within_tolerance"]}


def entry_from_file(env, kind):
    """A policy shipped before the manifest: measured here, its provenance from its metadata."""
    path = os.path.join(POLICIES, env, kind + ".safetensors")
    meta = read_metadata(path)
    data_return, _, data_norm = evaluate(path, 100, 2, stochastic=True)
    target, target_norm, _ = published_target(env, kind)
    return {"env": env, "kind": kind, "step": int(meta["steps"]), "seed": int(meta["seed"]),
            "run_steps": None, "hours": None, "machine": "an earlier development machine (shipped before 2026-12-15)",
            "data_return": data_return, "data_episodes": 100, "data_normalized": data_norm,
            "target_return": target, "target_normalized": target_norm,
            "within": abs(data_norm - target_norm) <= TOLERANCE[kind]}


def write_readme(entries):
    with open(os.path.join(POLICIES, "README.md"), "w") as f:
        f.write("# Shipped behaviour policies\n\n")
        f.write("Trained with `edac collect train` (online SAC, N = 2, rlkit settings, 2 × 256 networks, one "
                "thread per run) and chosen by `edac collect select`: the checkpoint whose data return (actions "
                "sampled, as `edac collect dataset` makes data) is nearest the mean return of D4RL's v2 file, "
                "within ±2 (medium) / ±4 (expert) normalised points where any checkpoint is "
                "([docs/datasets.md](../docs/datasets.md#choosing-the-behaviour-policies)). `edac collect dataset "
                "ENV KIND` uses them by default. Written by `scripts/ship_policies.py` from `policies.json`.\n\n")
        f.write("| env | kind | checkpoint step | run | trained on | data return (sampled) | normalised "
                "| D4RL's file | within | `edac eval` (deterministic, 10 ep., seed 42) | normalised |\n"
                "|---|---|---|---|---|---|---|---|---|---|---|\n")
        for e in sorted(entries, key=lambda e: (e["env"], KINDS.index(e["kind"]))):
            steps = e["run_steps"] if e["run_steps"] is not None else e["step"]
            precision = e.get("precision", "fp32")  # rows from before the option were fp32
            run = (f"`edac collect train {e['env']} --steps {steps} --seed {e['seed']}"
                   + (f" --precision {precision}" if precision != "fp32" else "") + " --out DIR`")
            if e["hours"] is not None:
                run += f", {e['hours']:.1f} h"
            f.write(f"| {e['env']} | {e['kind']} | {e['step']} | {run} | {e['machine']} "
                    f"| {e['data_return']:.1f} ({e['data_episodes']} ep.) | {e['data_normalized']:.1f} "
                    f"| {e['target_return']:.1f} ({e['target_normalized']:.1f}) "
                    f"| {'yes' if e['within'] else 'NO'} (±{TOLERANCE[e['kind']]:g}) "
                    f"| {e['eval'][0]:.1f} ± {e['eval'][1]:.1f} | {e['eval'][2]:.1f} |\n")
        f.write("\nA run rebuilds its checkpoints exactly on the same kind of machine; on another CPU oneDNN may "
                "choose other kernels, which round the networks' arithmetic differently, and the run then follows "
                "another trajectory.\n")


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("runs", nargs="+", help="finished collect train directories")
    parser.add_argument("--kinds", default="medium,expert", help="the kinds to ship from these runs")
    args = parser.parse_args()
    kinds = [k for k in args.kinds.split(",") if k]
    for k in kinds:
        if k not in KINDS:
            parser.error(f"--kinds: unknown kind '{k}' (known: {', '.join(KINDS)})")
    entries = {}
    if os.path.exists(MANIFEST):
        with open(MANIFEST) as f:
            entries = {(e["env"], e["kind"]): e for e in json.load(f)}
    here = machine()
    for run in args.runs:
        for kind in kinds:
            e = entry_from_run(run, kind, here)
            os.makedirs(os.path.join(POLICIES, e["env"]), exist_ok=True)
            dst = os.path.join(POLICIES, e["env"], kind + ".safetensors")
            shutil.copyfile(os.path.join(run, kind + ".safetensors"), dst)
            e["eval"] = evaluate(dst, 10, 42, stochastic=False)
            entries[(e["env"], kind)] = e
    for env in sorted(os.listdir(POLICIES)):
        for kind in KINDS:
            if (env, kind) not in entries and os.path.exists(os.path.join(POLICIES, env, kind + ".safetensors")):
                e = entry_from_file(env, kind)
                e["eval"] = evaluate(os.path.join(POLICIES, env, kind + ".safetensors"), 10, 42, stochastic=False)
                entries[(env, kind)] = e
    with open(MANIFEST, "w") as f:
        json.dump(sorted(entries.values(), key=lambda e: (e["env"], e["kind"])), f, indent=1)
        f.write("\n")
    write_readme(entries.values())
    print(open(os.path.join(POLICIES, "README.md")).read())


if __name__ == "__main__":
    main()
