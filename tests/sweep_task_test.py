#!/usr/bin/env python3
"""The Slurm backend's own logic against stand-in Slurm commands (sinfo, squeue, sbatch and
scontrol as small scripts on PATH, so that what they are asked and answer is known):
- a time above the partition's limit and sbatch --test-only refusing are errors before anything
  is written; sbatch failing is an error that records no job;
- the batch script carries the sweep's resources, --requeue and --signal=B:TERM@120;
- the script itself, run as Slurm runs it, trains its task's run; TERM with under 3 minutes of
  the time limit left checkpoints and requeues the task (scontrol requeue JOBID), TERM with more
  left (preemption, scontrol requeue) only checkpoints; the requeued task resumes the run.

Usage: sweep_task_test.py EDAC REPO WORK"""
import glob
import json
import os
import shutil
import signal
import subprocess
import sys
import time

import sweep_fixture

FAKES = {
    "sinfo": 'echo "2|4000|1-00:00:00|debug"\n',
    "squeue": 'case "$*" in *%L*) echo "$FAKE_TIME_LEFT" ;; esac\n',
    "sbatch": """case "$1" in
  --test-only) [ -z "$FAKE_TEST_REFUSES" ] || { echo "sbatch: error: fake refusal" >&2; exit 1; }; exit 0 ;;
esac
[ -z "$FAKE_SBATCH_FAILS" ] || { echo "sbatch: error: Batch job submission failed: fake" >&2; exit 1; }
echo 77
""",
    "scontrol": 'echo "$*" >> "$FAKE_SCONTROL_LOG"\n',
}


def fail(message):
    print("FAIL: " + message)
    sys.exit(1)


def main():
    edac, repo, work = os.path.abspath(sys.argv[1]), sys.argv[2], sys.argv[3]
    shutil.rmtree(work, ignore_errors=True)
    os.makedirs(work)
    fakebin = os.path.join(work, "bin")
    os.makedirs(fakebin)
    for name, body in FAKES.items():
        path = os.path.join(fakebin, name)
        with open(path, "w") as f:
            f.write("#!/bin/bash\n" + body)
        os.chmod(path, 0o755)
    scontrol_log = os.path.join(work, "scontrol.log")
    env = dict(os.environ, PATH=fakebin + ":" + os.environ["PATH"], FAKE_SCONTROL_LOG=scontrol_log, FAKE_TIME_LEFT="")
    env.pop("SLURM_JOB_ID", None)

    def run(args, check=True, **extra):
        r = subprocess.run(args, env=dict(env, **extra), stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
        if check and r.returncode != 0:
            fail(" ".join(args) + f" exited {r.returncode}:\n{r.stdout}")
        return r

    dataset = os.path.join(work, "hc.hdf5")
    sweep_fixture.make_tiny_dataset(edac, repo, dataset)

    def sweep_file(time_limit):
        path = os.path.join(work, "sweep.yaml")
        with open(path, "w") as f:
            f.write("name: tasktest\n" + sweep_fixture.tiny_base(dataset, epochs=40) + f"""grid:
  train_seed: [0, 1]
resources:
  cpus_per_run: 1
  mem: 1G
  time: "{time_limit}"
  partition: debug
  account: lab
  qos: short
  sbatch: ["--constraint=avx512"]
""")
        return path

    sweep_dir = os.path.join(work, "sweep")
    r = run([edac, "sweep", sweep_file("2-00:00:00"), "--backend", "slurm", "--dir", sweep_dir], check=False)
    if r.returncode != 1 or "above the time limit of partition debug (1440 minutes)" not in r.stdout \
            or os.path.exists(sweep_dir):
        fail("a time above the partition's limit was not refused before writing:\n" + r.stdout)
    spec = sweep_file("30:00")
    r = run([edac, "sweep", spec, "--backend", "slurm", "--dir", sweep_dir], check=False, FAKE_TEST_REFUSES="1")
    if r.returncode != 1 or "sbatch --test-only refused the job array: sbatch: error: fake refusal" not in r.stdout \
            or os.path.exists(sweep_dir):
        fail("sbatch --test-only refusing was not an error before writing:\n" + r.stdout)
    r = run([edac, "sweep", spec, "--backend", "slurm", "--dir", sweep_dir], check=False, FAKE_SBATCH_FAILS="1")
    if r.returncode != 1 or "sbatch failed (exit 1): sbatch: error: Batch job submission failed: fake" not in r.stdout \
            or os.path.exists(os.path.join(sweep_dir, "slurm", "jobs.jsonl")):
        fail("sbatch failing was not a clean error, or a job was recorded:\n" + r.stdout)

    # --only submits the cells it selects; the manifest lists them all.
    only_dir = os.path.join(work, "only")
    out = run([edac, "sweep", spec, "--backend", "slurm", "--dir", only_dir, "--only", "train_seed=1"]).stdout
    tasks = open(os.path.join(only_dir, "slurm", "submit-001.tasks")).read().split()
    manifest = json.load(open(os.path.join(only_dir, "manifest.json")))
    if "submitted job array 77: 1 of 1 runs" not in out or len(tasks) != 1 or "seed1" not in tasks[0] or \
            "#SBATCH --array=0-0\n" not in open(os.path.join(only_dir, "slurm", "submit-001.sh")).read() or \
            len(manifest["runs"]) != 2:
        fail(f"--only train_seed=1 did not submit only that run ({tasks}) with every run in the manifest:\n{out}")

    out = run([edac, "sweep", spec, "--backend", "slurm", "--dir", sweep_dir]).stdout
    if "submitted job array 77: 2 of 2 runs" not in out:
        fail("the submission did not report job 77:\n" + out)
    script_path = os.path.join(sweep_dir, "slurm", "submit-001.sh")
    script = open(script_path).read()
    for line in ("--array=0-1", "--cpus-per-task=1", "--mem=1024M", "--time=30", "--partition=debug", "--account=lab",
                 "--qos=short", "--requeue", "--signal=B:TERM@120", "--constraint=avx512"):
        if "#SBATCH " + line + "\n" not in script:
            fail("the batch script lacks #SBATCH " + line + ":\n" + script)
    runs = open(os.path.join(sweep_dir, "slurm", "submit-001.tasks")).read().split()

    def start_task(index, time_left):
        log = open(os.path.join(work, f"task{index}.log"), "a")
        return subprocess.Popen(["/bin/bash", script_path], env=dict(env, SLURM_JOB_ID=f"10{index}",
                                SLURM_ARRAY_TASK_ID=str(index), FAKE_TIME_LEFT=time_left),
                                stdout=log, stderr=subprocess.STDOUT)

    def term_after_checkpoint(proc, run_id):
        folder = os.path.join(sweep_dir, "runs", run_id, "checkpoints")
        deadline = time.monotonic() + 60
        while not glob.glob(os.path.join(folder, "step_*.safetensors")):
            if proc.poll() is not None or time.monotonic() > deadline:
                fail(f"{run_id} ended or stalled before its first checkpoint")
            time.sleep(0.05)
        proc.send_signal(signal.SIGTERM)
        return proc.wait(timeout=60)

    # The time-limit warning: TERM with 1:30 left checkpoints and requeues the task.
    rc = term_after_checkpoint(start_task(0, "1:30"), runs[0])
    requeues = open(scontrol_log).read() if os.path.exists(scontrol_log) else ""
    if rc != 143 or requeues.strip() != "requeue 100":
        fail(f"TERM near the time limit: exit {rc}, scontrol calls {requeues!r} (expected 143 and 'requeue 100')")
    # Preemption or scontrol requeue: TERM with 25 minutes left only checkpoints.
    rc = term_after_checkpoint(start_task(1, "25:00"), runs[1])
    requeues = open(scontrol_log).read()
    if rc != 143 or requeues.strip() != "requeue 100":
        fail(f"TERM with time left: exit {rc}, scontrol calls {requeues!r} (expected no new requeue)")
    # The requeued tasks resume their runs and finish.
    for index in (0, 1):
        p = start_task(index, "25:00")
        if p.wait(timeout=120) != 0:
            fail(f"task {index} did not finish after its requeue:\n" + open(os.path.join(work, f"task{index}.log")).read())
        log = open(os.path.join(work, f"task{index}.log")).read()
        if f"{runs[index]} (train_seed={index}): resume" not in log or "interrupted at update" not in log:
            fail(f"task {index} did not checkpoint and then resume:\n{log}")
    status = run([edac, "sweep", "status", sweep_dir]).stdout
    if "2 runs: 2 finished" not in status:
        fail("the runs are not finished:\n" + status)
    print("ok: limits and sbatch failures refused before writing; TERM near the time limit requeues, "
          "other TERMs only checkpoint; requeued tasks resume and finish")


if __name__ == "__main__":
    main()
