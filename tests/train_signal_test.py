#!/usr/bin/env python3
"""SIGINT and SIGTERM during training at full network size (3 x 256, N = 10, as the presets):
each stop checkpoints and exits 130 / 143, a second signal ends the process at once, and the
run resumes. Signals delivered to compute threads once corrupted oneDNN's GEMM heap state at
this size (the small networks of train_resume_test.py never showed it).

Usage: train_signal_test.py EDAC REPO WORK"""
import json
import os
import shutil
import signal
import subprocess
import sys
import time


def fail(message):
    print("FAIL: " + message)
    sys.exit(1)


def check_second_process_refused(edac, run, pid):
    """While a run goes, a resume or an --overwrite of its directory is refused, and nothing of it removed."""
    before = sorted(os.listdir(os.path.join(run, "checkpoints")))
    for command in ([edac, "train", "--resume", run],
                    [edac, "train", "--preset", "bc/hopper-medium", "--dataset", os.path.join(os.path.dirname(run),
                     "hopper.hdf5"), "--run_dir", run, "--overwrite"]):
        second = subprocess.run(command, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True, timeout=60)
        expected = f"is in use by another edac process (pid {pid})"
        if second.returncode != 1 or expected not in second.stderr:
            fail(f"{command[2]} beside a running run gave exit {second.returncode}:\n{second.stderr}")
    if not os.path.exists(os.path.join(run, "config.yaml")) or not before:
        fail("a refused second process removed the run's files")
    print(f"a second edac on the running run's directory was refused (pid {pid} named)")


def main():
    edac, repo, work = sys.argv[1], sys.argv[2], sys.argv[3]
    shutil.rmtree(work, ignore_errors=True)
    os.makedirs(work)
    dataset = os.path.join(work, "hopper.hdf5")
    subprocess.run([edac, "collect", "dataset", "hopper", "medium", "--size", "5000", "--seed", "3", "--out", dataset,
                    "--medium-policy", os.path.join(repo, "policies/hopper/medium.safetensors")],
                   check=True, stdout=subprocess.DEVNULL)
    run = os.path.join(work, "run")
    base = [edac, "train", "--preset", "edac/hopper-medium", "--num_critics", "10", "--dataset", dataset,
            "--num_epochs", "1000", "--num_updates_on_epoch", "50", "--eval_every", "4", "--eval_episodes", "2",
            "--checkpoint_every", "2", "--progress", "lines"]
    stops = [(signal.SIGINT, 1, "1"), (signal.SIGTERM, 2, "1"), (signal.SIGINT, 3, "2"), (signal.SIGTERM, 4, "2"),
             (signal.SIGINT, 6, "1"), (signal.SIGINT, 8, "2")]
    updates = 0
    for i, (sig, seconds, threads) in enumerate(stops):
        command = base + ["--run_dir", run, "--threads", threads] if i == 0 else \
            [edac, "train", "--resume", run, "--threads", threads]
        proc = subprocess.Popen(command, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
        time.sleep(seconds)
        if i == 3:
            check_second_process_refused(edac, run, proc.pid)
        proc.send_signal(sig)
        _, err = proc.communicate(timeout=300)
        if proc.returncode != 128 + sig:
            fail(f"{sig.name} after {seconds} s ({threads} threads) gave exit {proc.returncode}:\n{err}")
        with open(os.path.join(run, "summary.json")) as f:
            summary = json.load(f)
        if summary["status"] != "interrupted" or summary["updates"] < updates:
            fail(f"after {sig.name}: summary {summary}")
        updates = summary["updates"]
        print(f"{sig.name} after {seconds} s with {threads} threads: stopped at update {updates}")

    # A second signal does not wait for the checkpoint.
    proc = subprocess.Popen([edac, "train", "--resume", run], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    time.sleep(2)
    proc.send_signal(signal.SIGINT)
    proc.send_signal(signal.SIGINT)
    proc.communicate(timeout=60)
    if proc.returncode not in (130, -2):
        fail(f"two SIGINTs gave exit {proc.returncode}")
    print("OK")


if __name__ == "__main__":
    main()
