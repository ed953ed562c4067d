#!/usr/bin/env python3
"""edac sweep --backend slurm on a real one-node Slurm cluster with job accounting
(scripts/slurm_cluster.sh --accounting: slurmdbd on MariaDB): a sweep of 4 small runs as one
job array, one task requeued mid-run with `scontrol requeue`. Every run must finish with
metrics and final weights bit-identical to the same sweep run without interruption by the
local backend, the requeued run must have resumed from its checkpoint, and submitting the
finished sweep again must submit nothing. Once squeue has forgotten the ended jobs, status
must still give each run its Slurm state, from sacct. Requests above the cluster's limits and
a missing sbatch, and a sweep directory with a space, are refused before anything is written.

Usage: sweep_slurm_test.py EDAC REPO WORK
Slurm's packages missing: installed with scripts/setup.sh --slurm --no-build (never skipped)."""
import glob
import json
import os
import re
import shutil
import subprocess
import sys
import time

import state_file
import sweep_fixture

SLURM_PROGRAMS = ("munged", "slurmctld", "slurmd", "sbatch", "squeue", "scontrol", "sacct", "slurmdbd", "sacctmgr",
                  "mariadbd", "mariadb-install-db")


def fail(message):
    print("FAIL: " + message)
    sys.exit(1)


def run(args, env=None, check=True):
    r = subprocess.run(args, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    if check and r.returncode != 0:
        fail(" ".join(args) + f" exited {r.returncode}:\n{r.stdout}")
    return r


def status(edac, sweep_dir, env):
    return {row["id"]: row for row in json.loads(run([edac, "sweep", "status", sweep_dir, "--json"], env).stdout)}


def sweep_file(path, dataset, cpus=1, name="slurmtest", epochs=10):
    with open(path, "w") as f:
        f.write(f"name: {name}\n" + sweep_fixture.tiny_base(dataset, epochs) + f"""grid:
  algorithm: [edac, sac-n]
  train_seed: [0, 1]
resources:
  cpus_per_run: {cpus}
  mem: 1G
  time: "10:00"
""")


def tensors(path):
    _, t = state_file.read(path)
    return {name: raw for name, (_, raw) in t.items()}


def main():
    edac, repo, work = sys.argv[1], sys.argv[2], sys.argv[3]
    shutil.rmtree(work, ignore_errors=True)
    os.makedirs(work)
    if any(shutil.which(p) is None for p in SLURM_PROGRAMS):
        print("Slurm packages missing: installing them with scripts/setup.sh --slurm --no-build")
        run([os.path.join(repo, "scripts/setup.sh"), "--slurm", "--no-build"])
        missing = [p for p in SLURM_PROGRAMS if shutil.which(p) is None]
        if missing:
            fail("scripts/setup.sh --slurm did not provide " + ", ".join(missing))
    start = time.monotonic()

    dataset = os.path.join(work, "hc.hdf5")
    sweep_fixture.make_tiny_dataset(edac, repo, dataset)
    spec = os.path.join(work, "sweep.yaml")
    sweep_file(spec, dataset)

    # The reference: the same sweep, uninterrupted, by the local backend.
    local = os.path.join(work, "local")
    run([edac, "sweep", spec, "--backend", "local", "--jobs", "2", "--dir", local])

    cluster = os.path.join(work, "cluster")
    up = run([os.path.join(repo, "scripts/slurm_cluster.sh"), "up", cluster, "--accounting"])
    env = dict(os.environ, SLURM_CONF=os.path.join(cluster, "slurm.conf"))
    try:
        # Bad input, refused before anything is written: more CPUs than the node has.
        too_big = os.path.join(work, "too_big.yaml")
        sweep_file(too_big, dataset, cpus=64)
        r = run([edac, "sweep", too_big, "--backend", "slurm", "--dir", os.path.join(work, "too_big")], env, check=False)
        if r.returncode != 1 or "cpus_per_run = 64" not in r.stdout or os.path.exists(os.path.join(work, "too_big")):
            fail("a request above the cluster's CPUs was not refused cleanly before writing:\n" + r.stdout)
        # A sweep directory that an #SBATCH line cannot carry (a space).
        spaced = os.path.join(work, "with space")
        r = run([edac, "sweep", spec, "--backend", "slurm", "--dir", spaced], env, check=False)
        if r.returncode != 1 or "holds a space" not in r.stdout or os.path.exists(spaced):
            fail("a sweep directory with a space was not refused cleanly before writing:\n" + r.stdout)
        # sbatch missing.
        bare = dict(env, PATH="/nonexistent")
        r = run([os.path.abspath(edac), "sweep", spec, "--backend", "slurm", "--dir", os.path.join(work, "nosbatch")],
                bare, check=False)
        if r.returncode != 1 or "sbatch is not on PATH" not in r.stdout or os.path.exists(os.path.join(work, "nosbatch")):
            fail("a missing sbatch was not refused cleanly before writing:\n" + r.stdout)

        slurm = os.path.join(work, "slurm")
        out = run([edac, "sweep", spec, "--backend", "slurm", "--dir", slurm], env).stdout
        m = re.search(r"submitted job array (\d+): 4 of 4 runs", out)
        if not m:
            fail("no job array of 4 submitted:\n" + out)
        job = m.group(1)
        script = open(os.path.join(slurm, "slurm", "submit-001.sh")).read()
        for line in ("--array=0-3", "--cpus-per-task=1", "--mem=1024M", "--time=10", "--requeue",
                     "--signal=B:TERM@120"):
            if "#SBATCH " + line not in script:
                fail("the batch script lacks #SBATCH " + line + ":\n" + script)

        # Task 0, once it has a checkpoint and is still running, is requeued.
        target = open(os.path.join(slurm, "slurm", "submit-001.tasks")).read().split()[0]
        target_dir = os.path.join(slurm, "runs", target)
        deadline = time.monotonic() + 60
        while True:
            row = status(edac, slurm, env)[target]
            if row["state"] == "running" and glob.glob(os.path.join(target_dir, "checkpoints", "step_*.safetensors")):
                break
            if row["state"] == "finished":
                fail(target + " finished before it could be requeued (the runs are too short for this machine)")
            if time.monotonic() > deadline:
                fail(target + " never ran: " + json.dumps(row))
            time.sleep(0.1)
        requeued_at = row["updates_done"]
        run(["scontrol", "requeue", f"{job}_0"], env)
        print(f"requeued task {job}_0 ({target}) at update {requeued_at}")

        deadline = time.monotonic() + 150
        while True:
            rows = status(edac, slurm, env)
            if all(r["state"] == "finished" for r in rows.values()):
                break
            if any(r["state"] in ("failed", "unreadable") for r in rows.values()) or time.monotonic() > deadline:
                fail("the Slurm sweep did not finish:\n" + run([edac, "sweep", "status", slurm], env).stdout)
            time.sleep(1)
        log = open(os.path.join(slurm, "logs", f"slurm-{job}_0.log")).read()
        if "DUE TO JOB REQUEUE" not in log or f"{target} (algorithm=edac train_seed=0): resume" not in log:
            fail("task 0 was not requeued and resumed from its checkpoint:\n" + log)
        if "interrupted at update" not in log:
            fail("task 0 did not checkpoint on Slurm's TERM:\n" + log)

        for run_id in status(edac, slurm, env):
            a, b = os.path.join(local, "runs", run_id), os.path.join(slurm, "runs", run_id)
            for name in ("metrics.jsonl", "metrics.csv"):
                if open(os.path.join(a, name), "rb").read() != open(os.path.join(b, name), "rb").read():
                    fail(f"{run_id}: {name} differs between the Slurm sweep and the uninterrupted local one")
            final = "checkpoints/step_%09d.safetensors" % 400
            if tensors(os.path.join(a, final)) != tensors(os.path.join(b, final)):
                fail(f"{run_id}: the final weights differ between the Slurm sweep and the local one")

        again = run([edac, "sweep", spec, "--backend", "slurm", "--dir", slurm], env).stdout
        if "nothing to submit" not in again:
            fail("re-submitting the finished sweep submitted something:\n" + again)
        jobs = open(os.path.join(slurm, "slurm", "jobs.jsonl")).read().splitlines()
        if len(jobs) != 1:
            fail("jobs.jsonl records more than one submission: " + str(jobs))
        print(run([edac, "sweep", "status", slurm], env).stdout)

        # edac sweep cancel: scancel; the running runs checkpoint; submitting again resumes them.
        long_spec = os.path.join(work, "long.yaml")
        sweep_file(long_spec, dataset, name="slurmcancel", epochs=60)
        cancel_dir = os.path.join(work, "cancel")
        run([edac, "sweep", long_spec, "--backend", "slurm", "--dir", cancel_dir], env)
        deadline = time.monotonic() + 60
        while not any(r["state"] == "running" and r["updates_done"] > 0 for r in status(edac, cancel_dir, env).values()):
            if time.monotonic() > deadline:
                fail("no run of the second sweep got going")
            time.sleep(0.1)
        out = run([edac, "sweep", "cancel", cancel_dir], env).stdout
        if not out.startswith("scancel "):
            fail("edac sweep cancel did not scancel the job:\n" + out)
        deadline = time.monotonic() + 60
        while any(r["state"] == "running" or r["slurm"].startswith("COMPLETING")
                  for r in status(edac, cancel_dir, env).values()):
            if time.monotonic() > deadline:
                fail("runs still running after edac sweep cancel")
            time.sleep(0.2)
        rows = status(edac, cancel_dir, env)
        stopped = [r for r in rows.values() if r["state"] == "interrupted"]
        if not stopped or any(not r["slurm"].startswith("CANCELLED") for r in rows.values()):
            fail("after edac sweep cancel: " + json.dumps(rows, indent=1))
        for r in stopped:
            if not glob.glob(os.path.join(r["run_dir"], "checkpoints", "step_*.safetensors")):
                fail(r["id"] + " was cancelled without a checkpoint")
        again = run([edac, "sweep", long_spec, "--backend", "slurm", "--dir", cancel_dir], env).stdout
        if "4 of 4 runs" not in again:
            fail("the cancelled sweep was not submitted again whole:\n" + again)
        print(f"cancel: {len(stopped)} running runs checkpointed, the sweep submitted again")

        # Accounting: once squeue has forgotten the first sweep's job (MinJobAge, purged about
        # once a minute), status still gives every run its final Slurm state, from sacct.
        deadline = time.monotonic() + 150
        def squeue_lists_job():  # a purged job: squeue says "Invalid job id" on stderr, nothing on stdout
            return subprocess.run(["squeue", "-h", "-r", "-t", "all", "-j", job, "-o", "%i"], env=env, text=True,
                                  stdout=subprocess.PIPE, stderr=subprocess.DEVNULL).stdout.strip()
        while squeue_lists_job():
            if time.monotonic() > deadline:
                fail(f"squeue still lists job {job} long after it ended (MinJobAge is 2 s)")
            time.sleep(2)
        rows = status(edac, slurm, env)
        tasks = open(os.path.join(slurm, "slurm", "submit-001.tasks")).read().split()
        for i, run_id in enumerate(tasks):
            if rows[run_id]["slurm"] != f"COMPLETED {job}_{i}":
                fail(f"{run_id}: squeue has forgotten job {job}, and status says '{rows[run_id]['slurm']}', "
                     f"not 'COMPLETED {job}_{i}' from sacct")
        print(f"sacct: the 4 tasks of job {job} COMPLETED, after squeue forgot them")
    finally:
        subprocess.run([os.path.join(repo, "scripts/slurm_cluster.sh"), "down", cluster])
    print(f"ok: 4 runs on Slurm, one requeued at update {requeued_at}, bit-identical to the local sweep; "
          f"re-submission submitted nothing ({time.monotonic() - start:.0f} s)")


if __name__ == "__main__":
    main()
