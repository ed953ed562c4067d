#!/usr/bin/env python3
"""edac sweep --backend local as a user runs it, and edac report on its result:
- bad sweep files are refused with the file, line, cell and key, before anything is written;
- Ctrl-C (SIGINT to the sweep) checkpoints every running run, and the same command resumes
  them: metrics and final weights bit-identical to an uninterrupted sweep; a finished sweep
  trains nothing; edac sweep cancel stops a running pool the same way; after SIGKILL to the
  sweep and its runs, the same command resumes them from their checkpoints, bit-identical;
- edac report's tables hold the runs' own last / best scores (mean ± std over seeds) beside the
  paper's, and its figure data the seeds' curves.

Usage: sweep_local_test.py EDAC REPO WORK"""
import csv
import glob
import json
import os
import re
import shutil
import signal
import statistics
import subprocess
import sys
import time

import state_file
import sweep_fixture


def fail(message):
    print("FAIL: " + message)
    sys.exit(1)


def run(args, check=True):
    r = subprocess.run(args, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    if check and r.returncode != 0:
        fail(" ".join(args) + f" exited {r.returncode}:\n{r.stdout}")
    return r




def write(path, text):
    with open(path, "w") as f:
        f.write(text)
    return path


def statuses(edac, sweep_dir):
    return {r["id"]: r for r in json.loads(run([edac, "sweep", "status", sweep_dir, "--json"]).stdout)}


def wait_running_with_checkpoints(edac, sweep_dir, count, proc):
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline:
        if proc.poll() is not None:
            fail("the sweep ended before it could be stopped:\n" + proc.stdout.read())
        if os.path.exists(os.path.join(sweep_dir, "manifest.json")):
            rows = statuses(edac, sweep_dir)
            running = [i for i, r in rows.items() if r["state"] == "running" and
                       glob.glob(os.path.join(sweep_dir, "runs", i, "checkpoints", "step_*.safetensors"))]
            if len(running) >= count:
                return running
        time.sleep(0.05)
    fail("runs never got going in " + sweep_dir)


def tensors(path):
    _, t = state_file.read(path)
    return {name: raw for name, (_, raw) in t.items()}


def check_bad_input(edac, work, dataset):
    base = sweep_fixture.tiny_base(dataset)
    cases = [
        ("unknown grid key", base + "grid:\n  num_critcs: [2, 5]\n", ["bad.yaml:15:", "grid key 'num_critcs'", "num_critics"]),
        ("empty grid", base + "grid: {}\n", ["grid is empty"]),
        ("empty value list", base + "grid:\n  train_seed: []\n", ["bad.yaml:15:", "'train_seed' has an empty list"]),
        ("two cells, one id", base + "grid:\n  num_epochs: [10, 20]\n", ["cells 1 (num_epochs=10) and 2 (num_epochs=20)", "same run"]),
        ("a bad cell", base + "grid:\n  num_critics: [2, 0]\n", ["cell 2 (num_critics=0)", "num_critics = 0 must be in"]),
        ("unknown sweep key", base + "gird:\n  train_seed: [0]\n", ["unknown sweep key 'gird'", "did you mean 'grid'"]),
        ("no runs", base, ["no runs: give grid:"]),
        ("resources above the machine", base + "grid:\n  train_seed: [0]\nresources:\n  cpus_per_run: 1000\n",
         ["cpus_per_run = 1000 is more than this machine's"]),
        ("bad time", base + "grid:\n  train_seed: [0]\nresources:\n  time: 2h\n", ["resources.time = '2h' is not a Slurm time"]),
        ("not YAML", "grid: [1, 2\n", ["bad.yaml:", "not valid YAML"]),
        ("a run needing more memory than it asks for",
         base.replace("num_critics: 2", "num_critics: 500").replace("hidden_dim: 32", "hidden_dim: 1024") +
         "grid:\n  train_seed: [0]\nresources:\n  mem: 1G\n",
         ["cell 1 (train_seed=0) needs about", "more than resources.mem = 1G"]),
    ]
    for name, text, expected in cases:
        path = write(os.path.join(work, "bad.yaml"), text)
        target = os.path.join(work, "bad-sweep")
        r = run([edac, "sweep", path, "--dir", target], check=False)
        if r.returncode != 1 or "edac: error:" not in r.stdout:
            fail(f"{name}: expected a clean error (exit 1), got {r.returncode}:\n{r.stdout}")
        for e in expected:
            if e not in r.stdout:
                fail(f"{name}: the error does not say '{e}':\n{r.stdout}")
        if os.path.exists(target):
            fail(f"{name}: the refused sweep wrote {target}")
    print(f"bad input: {len(cases)} sweep files refused before anything was written")


def same_files(a, b, names):
    return all(open(os.path.join(a, n), "rb").read() == open(os.path.join(b, n), "rb").read() for n in names)


def check_only(edac, work, spec, reference):
    """--only trains a subset of the cells now and lists the rest as pending; the same command
    without it trains the rest: every run as the full sweep's."""
    only = os.path.join(work, "only")
    bad = run([edac, "sweep", spec, "--dir", only, "--only", "algorithm=sacn"], check=False)
    if bad.returncode != 1 or "--only algorithm=sacn matches no cell" not in bad.stdout or \
       "its cells have algorithm = edac, sac-n" not in bad.stdout or os.path.exists(only):
        fail(f"--only with a value no cell has was not refused before anything was written:\n{bad.stdout}")
    typo = run([edac, "sweep", spec, "--dir", only, "--only", "algoritm=sac-n"], check=False)
    if typo.returncode != 1 or "did you mean 'algorithm'" not in typo.stdout or os.path.exists(only):
        fail(f"--only with an unknown key was not refused:\n{typo.stdout}")
    # --only before the file takes one value, not the file name.
    first = run([edac, "sweep", "--only", "algorithm=sac-n", spec, "--jobs", "2", "--dir", only]).stdout
    if "--only selects 2 of the sweep's 4 runs" not in first or "2 of 2 runs to train" not in first:
        fail("--only algorithm=sac-n did not train 2 runs:\n" + first)
    rows = statuses(edac, only)
    states = sorted((r["state"], i.split("-")[0]) for i, r in rows.items())
    if states != [("finished", "sac"), ("finished", "sac"), ("pending", "edac"), ("pending", "edac")]:
        fail(f"after --only algorithm=sac-n the sweep's runs are {states}")
    rest = run([edac, "sweep", spec, "--jobs", "2", "--dir", only]).stdout
    if "2 of 4 runs to train" not in rest:
        fail("the sweep without --only did not train the 2 runs left:\n" + rest)
    for run_id in rows:
        if not same_files(os.path.join(reference, "runs", run_id), os.path.join(only, "runs", run_id),
                          ("metrics.jsonl", "metrics.csv")):
            fail(f"{run_id}: trained in two parts of the sweep, its metrics differ from the whole sweep's")
    print("--only: a subset trained, the rest pending, then trained: every run as the whole sweep's")


def main():
    edac, repo, work = sys.argv[1], sys.argv[2], sys.argv[3]
    shutil.rmtree(work, ignore_errors=True)
    os.makedirs(work)
    dataset = os.path.join(work, "hc.hdf5")
    sweep_fixture.make_tiny_dataset(edac, repo, dataset)
    check_bad_input(edac, work, dataset)

    spec = write(os.path.join(work, "sweep.yaml"), "name: localtest\n" + sweep_fixture.tiny_base(dataset) +
                 "grid:\n  algorithm: [edac, sac-n]\n  train_seed: [0, 1]\n")
    dry = run([edac, "sweep", spec, "--dry-run", "--dir", os.path.join(work, "dry")]).stdout
    if "4 runs" not in dry or os.path.exists(os.path.join(work, "dry")):
        fail("--dry-run did not list 4 runs without writing:\n" + dry)

    reference = os.path.join(work, "reference")
    run([edac, "sweep", spec, "--jobs", "2", "--dir", reference])
    check_only(edac, work, spec, reference)
    # A run directory with files but no config.yaml (a copy that stopped early) is left alone.
    first_id = sorted(statuses(edac, reference))[0]
    partial = os.path.join(work, "partial")
    kept = os.path.join(partial, "runs", first_id, "checkpoints", "step_000000040.safetensors")
    os.makedirs(os.path.dirname(kept))
    write(kept, "a checkpoint copied without its run's config.yaml")
    out = run([edac, "sweep", spec, "--jobs", "2", "--dir", partial], check=False).stdout
    if f"{first_id}: unreadable" not in out or "no config.yaml (a partial copy?)" not in out or not os.path.exists(kept):
        fail(f"a run directory holding files but no config.yaml was not left alone:\n{out}")

    # The same sweep on another dataset file is refused in the same directory: a run's scores
    # belong to its data, and the data is not in the run id.
    copy = shutil.copy(dataset, os.path.join(work, "hc-copy.hdf5"))
    other = write(os.path.join(work, "other-data.yaml"), "name: localtest\n" + sweep_fixture.tiny_base(copy) +
                  "grid:\n  algorithm: [edac, sac-n]\n  train_seed: [0, 1]\n")
    refused = run([edac, "sweep", other, "--dir", reference], check=False)
    if refused.returncode != 1 or f"was trained on dataset {dataset}, but cell 1" not in refused.stdout or \
       "hc-copy.hdf5" not in refused.stdout:
        fail(f"a sweep on another dataset was not refused in the first one's directory:\n{refused.stdout}")

    # Ctrl-C: the sweep passes SIGINT on once; each run checkpoints; the same command resumes.
    stopped = os.path.join(work, "stopped")
    proc = subprocess.Popen([edac, "sweep", spec, "--jobs", "2", "--dir", stopped], stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True)
    running = wait_running_with_checkpoints(edac, stopped, 2, proc)
    proc.send_signal(signal.SIGINT)
    out, _ = proc.communicate(timeout=60)
    if proc.returncode != 130:
        fail(f"the stopped sweep exited {proc.returncode}, not 130:\n{out}")
    counts = re.search(r"(\d+) finished, (\d+) interrupted, (\d+) not started, (\d+) failed", out)
    if not counts or int(counts[2]) != len(running) or sum(int(c) for c in counts.groups()) != 4:
        fail(f"the stopped sweep's summary does not count its {len(running)} stopped runs and the rest:\n{out}")
    rows = statuses(edac, stopped)
    for i in running:
        if rows[i]["state"] != "interrupted":
            fail(f"{i} is {rows[i]['state']} after Ctrl-C, not interrupted:\n{out}")
    if any(r["state"] == "running" for r in rows.values()):
        fail("a run is still running after the sweep stopped")
    resumed = run([edac, "sweep", spec, "--jobs", "2", "--dir", stopped])
    if resumed.stdout.count("] resume ") + resumed.stdout.count("] extend ") < len(running):
        fail("the re-run did not resume the interrupted runs:\n" + resumed.stdout)
    for run_id, row in statuses(edac, stopped).items():
        if row["state"] != "finished":
            fail(f"{run_id} is {row['state']} after the re-run")
        a, b = os.path.join(reference, "runs", run_id), os.path.join(stopped, "runs", run_id)
        for name in ("metrics.jsonl", "metrics.csv"):
            if open(os.path.join(a, name), "rb").read() != open(os.path.join(b, name), "rb").read():
                fail(f"{run_id}: {name} differs from the uninterrupted sweep")
        final = "checkpoints/step_%09d.safetensors" % 400
        if tensors(os.path.join(a, final)) != tensors(os.path.join(b, final)):
            fail(f"{run_id}: final weights differ from the uninterrupted sweep")
    again = run([edac, "sweep", spec, "--dir", stopped]).stdout
    if "0 of 4 runs to train" not in again:
        fail("a finished sweep trained again:\n" + again)
    print(f"Ctrl-C: {len(running)} runs stopped, resumed, bit-identical; the finished sweep trains nothing")

    # SIGKILL to the sweep and its runs (an OOM kill, a lost machine): nothing is written at the
    # kill, each run's summary.json still says "running", and the same command resumes them.
    # Runs long enough (40 epochs) to be killed in the middle, with their own uninterrupted reference.
    long_spec = write(os.path.join(work, "long.yaml"), "name: localkill\n" + sweep_fixture.tiny_base(dataset, epochs=40) +
                      "grid:\n  train_seed: [0, 1]\n")
    long_reference = os.path.join(work, "long-reference")
    run([edac, "sweep", long_spec, "--jobs", "2", "--dir", long_reference])
    killed = os.path.join(work, "killed")
    proc = subprocess.Popen([edac, "sweep", long_spec, "--jobs", "2", "--dir", killed], stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True)
    running = wait_running_with_checkpoints(edac, killed, 2, proc)
    deadline = time.monotonic() + 60
    while not all(os.path.exists(os.path.join(killed, "runs", i, "summary.json")) for i in running):
        if time.monotonic() > deadline:
            fail("the runs wrote no summary.json at their evaluations")
        time.sleep(0.05)
    pids = [r["pid"] for i, r in statuses(edac, killed).items() if i in running]  # the lock holders
    proc.kill()
    for pid in pids:
        os.kill(pid, signal.SIGKILL)
    proc.communicate(timeout=60)
    deadline = time.monotonic() + 30
    while any(r["state"] == "running" for r in statuses(edac, killed).values()):
        if time.monotonic() > deadline:
            fail("a run still holds its lock after SIGKILL")
        time.sleep(0.05)
    rows = statuses(edac, killed)
    for i in running:
        if rows[i]["state"] != "interrupted":
            fail(f"{i} is {rows[i]['state']} after SIGKILL, not interrupted: {rows[i]}")
    resumed = run([edac, "sweep", long_spec, "--jobs", "2", "--dir", killed])
    if resumed.stdout.count("] resume ") < len(running):
        fail("the re-run did not resume the killed runs:\n" + resumed.stdout)
    for run_id, row in statuses(edac, killed).items():
        a, b = os.path.join(long_reference, "runs", run_id), os.path.join(killed, "runs", run_id)
        if row["state"] != "finished" or \
           open(os.path.join(a, "metrics.jsonl"), "rb").read() != open(os.path.join(b, "metrics.jsonl"), "rb").read():
            fail(f"{run_id} ({row['state']}): not finished as the uninterrupted sweep after SIGKILL and a re-run")
    print(f"SIGKILL: {len(running)} runs killed, resumed, bit-identical")

    # edac sweep cancel: the pool gets SIGINT, its runs checkpoint.
    cancelled = os.path.join(work, "cancelled")
    proc = subprocess.Popen([edac, "sweep", spec, "--jobs", "2", "--dir", cancelled], stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True)
    wait_running_with_checkpoints(edac, cancelled, 1, proc)
    c = run([edac, "sweep", "cancel", cancelled]).stdout
    out, _ = proc.communicate(timeout=60)
    if "stopping the local pool" not in c or proc.returncode != 130:
        fail(f"edac sweep cancel did not stop the pool (exit {proc.returncode}):\n{c}\n{out}")

    # edac report: the numbers are the runs' own.
    report = os.path.join(work, "report")
    run([edac, "report", reference, "--out", report])
    with open(os.path.join(report, "cells.csv")) as f:
        cells = {r["group"]: r for r in csv.DictReader(f)}
    for algorithm in ("edac", "sac-n"):
        lasts, bests = [], []
        for run_id in statuses(edac, reference):
            if run_id.startswith(algorithm + "-halfcheetah"):
                with open(os.path.join(reference, "runs", run_id, "summary.json")) as f:
                    s = json.load(f)
                lasts.append(s["last"]["normalized_score"])
                bests.append(s["best"]["normalized_score"])
        cell = cells[algorithm]
        if cell["seeds"] != "2" or cell["task"] != "halfcheetah-medium":
            fail(f"report cell {algorithm}: {cell}")
        for key, values in (("last", lasts), ("best", bests)):
            if abs(float(cell[key + "_mean"]) - statistics.mean(values)) > 1e-4 or \
               abs(float(cell[key + "_std"]) - statistics.pstdev(values)) > 1e-4:
                fail(f"report {algorithm} {key}: {cell[key + '_mean']} ± {cell[key + '_std']}, runs say {values}")
    md = open(os.path.join(report, "report.md")).read()
    if "65.9 ± 0.6" not in md or "67.7 ± 1.0" not in md:
        fail("the report lacks the paper's / CORL's EDAC halfcheetah-medium numbers:\n" + md)
    curves = json.load(open(os.path.join(report, "curves.json")))
    edac_curve = next(s for s in curves["series"] if s["group"] == "edac")
    if len(edac_curve["points"]) != 10 or any(p["n"] != 2 for p in edac_curve["points"]):
        fail("curves.json: the EDAC curve should have 10 points of 2 seeds each")
    # The figure, through the plotting path: one line per algorithm, the published scores dashed.
    svg = open(os.path.join(report, "curves-halfcheetah-medium.svg")).read()
    for label in ("algorithm=edac", "algorithm=sac-n", "paper edac 65.9", "CORL sac-n"):
        if label not in svg:
            fail(f"curves-halfcheetah-medium.svg lacks '{label}'")
    bad = run([edac, "report", reference, "--group-by", "num_critcs", "--out", report], check=False)
    if bad.returncode != 1 or "did you mean 'num_critics'" not in bad.stdout:
        fail("--group-by with an unknown key was not refused clearly:\n" + bad.stdout)
    print("report: last / best per algorithm match the runs' summaries; curves have 2 seeds per point; "
          "the figure has both algorithms and the published scores")


if __name__ == "__main__":
    main()
