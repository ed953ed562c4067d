#!/usr/bin/python3
"""Copies the behaviour policies from `edac collect train` runs into policies/<env>/ and writes
policies/README.md with the exact command, the steps and the returns.

    scripts/ship_policies.py RUN_DIR [RUN_DIR ...]

medium: the first checkpoint whose evaluation return reached the run's medium threshold (one
third of D4RL's expert reference return); if none did, the checkpoint closest to one third of
the run's best return (said so in the README). expert: the checkpoint with the best evaluation
return. Each shipped policy is also measured as the data sees it: 10 000 rows collected with
sampled actions (`edac collect dataset`), whose complete episodes give the dataset's return.
Training is deterministic, so `edac collect train ENV --steps STEP --seed SEED` rebuilds the
checkpoint at STEP exactly.
"""
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
EDAC = os.path.join(ROOT, "build", "edac")


def reference_returns():
    """D4RL's random and expert reference returns, from edac's env registry (one copy of them)."""
    out = {}
    for env in ("halfcheetah", "hopper", "walker2d"):
        info = json.loads(subprocess.run([EDAC, "env", "info", env, "--json"], check=True, capture_output=True,
                                         text=True).stdout)
        out[env] = (info["ref_min_score"], info["ref_max_score"])
    return out


REF = reference_returns()
# For context: BC's normalised scores on D4RL's medium-v2 datasets (EDAC paper Table 1, see
# docs/algorithms.md#paper-table-1), a rough proxy of how good those datasets' behaviour policies were.
BC_ON_D4RL_MEDIUM = {"halfcheetah": 43.2, "hopper": 54.1, "walker2d": 70.9}


def normalised(env, ret):
    lo, hi = REF[env]
    return 100 * (ret - lo) / (hi - lo)


def sampled_return(env, kind, policy):
    with tempfile.TemporaryDirectory() as tmp:
        out = os.path.join(tmp, "d.hdf5")
        text = subprocess.run([EDAC, "collect", "dataset", env, kind, "--out", out, "--size", "10000",
                               f"--{kind}-policy", policy, "--seed", "0"],
                              check=True, capture_output=True, text=True).stdout
    m = re.search(r"(\d+) complete episodes, mean return (-?[\d.]+)", text)
    return int(m.group(1)), float(m.group(2))


def deterministic_eval(policy):
    out = subprocess.run([EDAC, "eval", policy, "--episodes", "10", "--seed", "42", "--json"],
                         check=True, capture_output=True, text=True).stdout
    d = json.loads(out)
    return d["mean_return"], d["std_return"], d["normalized_score"]


def main():
    rows = []
    for run in sys.argv[1:]:
        log = [json.loads(line) for line in open(os.path.join(run, "training_log.jsonl"))]
        first = subprocess.run([EDAC, "env", "info", os.path.basename(run.rstrip("/")).split("-")[1], "--json"],
                               check=True, capture_output=True, text=True).stdout
        env = json.loads(first)["name"]
        seed = int(re.search(r"seed(\d+)", run).group(1)) if "seed" in run else 0
        threshold = REF[env][1] / 3
        best = max(log, key=lambda r: r["eval_return"])
        reached = [r for r in log if r["eval_return"] >= threshold]
        medium = reached[0] if reached else min(log, key=lambda r: abs(r["eval_return"] - best["eval_return"] / 3))
        os.makedirs(os.path.join(ROOT, "policies", env), exist_ok=True)
        for kind, rec in (("medium", medium), ("expert", best)):
            src = os.path.join(run, "policies", f"step_{rec['step']:08d}.safetensors")
            dst = os.path.join(ROOT, "policies", env, f"{kind}.safetensors")
            shutil.copyfile(src, dst)
            episodes, ret = sampled_return(env, kind, dst)
            eval10, eval10_std, eval10_norm = deterministic_eval(dst)
            rows.append({"env": env, "kind": kind, "step": rec["step"], "seed": seed, "eval_return": rec["eval_return"],
                         "eval_norm": normalised(env, rec["eval_return"]), "sampled_return": ret,
                         "sampled_norm": normalised(env, ret), "episodes": episodes,
                         "eval10": eval10, "eval10_std": eval10_std, "eval10_norm": eval10_norm,
                         "note": "" if kind == "expert" or reached else "threshold not reached: closest to 1/3 of best",
                         "run_steps": log[-1]["step"], "seconds": log[-1]["seconds"]})
    with open(os.path.join(ROOT, "policies", "README.md"), "w") as f:
        f.write("# Shipped behaviour policies\n\n")
        f.write("Trained on the 2-core development machine with `edac collect train` (online SAC, N = 2, rlkit "
                "settings, 2 × 256 networks, one thread per run). `edac collect dataset ENV KIND` uses them "
                "by default. Written by `scripts/ship_policies.py`.\n\n")
        f.write("| env | kind | checkpoint step | command that rebuilds it exactly | training eval (deterministic, 5 ep.) "
                "| `edac eval` (deterministic, 10 ep., seed 42) | normalised | data return (sampled actions) | normalised "
                "| note |\n|---|---|---|---|---|---|---|---|---|---|\n")
        for r in rows:
            cmd = f"`edac collect train {r['env']} --steps {r['step']} --seed {r['seed']} --out DIR`"
            f.write(f"| {r['env']} | {r['kind']} | {r['step']} | {cmd} | {r['eval_return']:.1f} "
                    f"| {r['eval10']:.1f} ± {r['eval10_std']:.1f} | {r['eval10_norm']:.1f} "
                    f"| {r['sampled_return']:.1f} ({r['episodes']} ep.) | {r['sampled_norm']:.1f} | {r['note']} |\n")
        f.write("\nD4RL's reference returns (normalised 0 and 100): "
                + ", ".join(f"{e} {lo:g} / {hi:g}" for e, (lo, hi) in REF.items())
                + ". For comparison with D4RL's medium level, BC trained on D4RL's medium-v2 datasets scores "
                + ", ".join(f"{e} {v}" for e, v in BC_ON_D4RL_MEDIUM.items())
                + " (EDAC paper, Table 1). The medium threshold here is one third of the expert reference return, "
                "as D4RL describes its medium policies.\n\n")
        f.write("Training runs (steps reached, wall time on 2 cores shared by up to three runs): "
                + "; ".join(sorted({f"{r['env']} seed {r['seed']}: {r['run_steps']} steps in {r['seconds'] / 60:.0f} min"
                                    for r in rows})) + ".\n")
    print(open(os.path.join(ROOT, "policies", "README.md")).read())


if __name__ == "__main__":
    main()
