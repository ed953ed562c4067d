#!/usr/bin/env python3
"""`edac collect train` stopped at random moments (SIGKILL, SIGINT, SIGTERM) and resumed each
time must end with the same bytes as an uninterrupted run with the same seed: every policy
checkpoint, medium/expert, the replay buffer file and the training log (less its wall times).
A finished run extended with --resume --steps must equal a run of that length from the start.
Bad resumes (no state, a corrupt state, a changed option, fewer steps) must be refused with a
clear error and leave the run untouched. The same holds in --precision bf16, which the run
records and keeps.

Usage: collect_resume_test.py EDAC WORK
The kill delays are random (the seed is printed so a failure can be replayed with
EDAC_RESUME_TEST_SEED)."""
import json
import os
import random
import shutil
import subprocess
import sys
import time

from stop_and_resume import fail, stop_and_resume

STEPS = 6000
ARGS = ["hopper", "--start-steps", "500", "--checkpoint-every", "1000", "--state-every", "1200",
        "--eval-episodes", "1", "--dataset-rows", "3000", "--hidden", "32,32", "--threads", "1"]


def read(path):
    with open(path, "rb") as f:
        return f.read()


def without_seconds(path):
    rows = []
    with open(path) as f:
        for line in f:
            row = json.loads(line)
            row.pop("seconds", None)
            rows.append(row)
    return rows


def same_run(a, b, what):
    names_a = sorted(os.listdir(os.path.join(a, "policies")))
    if names_a != sorted(os.listdir(os.path.join(b, "policies"))):
        fail(what + ": the policy checkpoints differ in name")
    for name in names_a:
        if read(os.path.join(a, "policies", name)) != read(os.path.join(b, "policies", name)):
            fail(what + ": policies/" + name + " differs")
    for name in ("buffer.hdf5", "expert.safetensors"):
        if read(os.path.join(a, name)) != read(os.path.join(b, name)):
            fail(what + ": " + name + " differs")
    if os.path.exists(os.path.join(a, "medium.safetensors")) != os.path.exists(os.path.join(b, "medium.safetensors")):
        fail(what + ": medium.safetensors exists in only one run")
    if without_seconds(os.path.join(a, "training_log.jsonl")) != without_seconds(os.path.join(b, "training_log.jsonl")):
        fail(what + ": training_log.jsonl differs")
    ja, jb = (json.load(open(os.path.join(d, "collect.json"))) for d in (a, b))
    ja.pop("seconds")
    jb.pop("seconds")
    if ja != jb:
        fail(what + ": collect.json differs")
    return len(names_a)


def refused(edac, args, expect, run_dir):
    before = {n: read(os.path.join(run_dir, n)) for n in ("state.safetensors", "training_log.jsonl")}
    proc = subprocess.run([edac, "collect", "train", *args], capture_output=True, text=True)
    if proc.returncode == 0 or expect not in proc.stderr:
        fail(f"{' '.join(args)}: expected an error containing {expect!r}, got exit {proc.returncode}: {proc.stderr}")
    for n, data in before.items():
        if read(os.path.join(run_dir, n)) != data:
            fail(f"{' '.join(args)}: the refused resume changed {n}")
    print(f"  refused: {proc.stderr.strip()}")


def main():
    edac, work = sys.argv[1], sys.argv[2]
    seed = int(os.environ.get("EDAC_RESUME_TEST_SEED", str(int(time.time() * 1000) % 100000)))
    print(f"kill-delay seed {seed}")
    rng = random.Random(seed)
    shutil.rmtree(work, ignore_errors=True)
    os.makedirs(work)

    reference = os.path.join(work, "reference")
    start = time.monotonic()
    subprocess.run([edac, "collect", "train", *ARGS, "--steps", str(STEPS), "--out", reference], check=True,
                   stdout=subprocess.DEVNULL)
    duration = time.monotonic() - start
    print(f"uninterrupted run: {duration:.2f} s")

    stopped = os.path.join(work, "stopped")

    def check_stopped(sig, out):
        if "--resume" not in out:
            fail(f"after {sig.name} the output does not say how to resume: {out}")

    kills = stop_and_resume([edac, "collect", "train", *ARGS, "--steps", str(STEPS), "--out", stopped, "--overwrite"],
                            [edac, "collect", "train", "--resume", stopped],
                            lambda: os.path.exists(os.path.join(stopped, "state.safetensors")), rng, duration * 0.6,
                            check_stopped)
    print(f"finished after {kills} stops")
    n = same_run(reference, stopped, "stopped and resumed")
    print(f"OK: {n} policies, the buffer and the log identical to the uninterrupted run")

    # A finished shorter run, extended.
    extended = os.path.join(work, "extended")
    subprocess.run([edac, "collect", "train", *ARGS, "--steps", "3500", "--out", extended], check=True,
                   stdout=subprocess.DEVNULL)
    refused(edac, ["--resume", extended, "--seed", "3"], "--seed cannot be changed", extended)
    refused(edac, ["--resume", extended, "--steps", "3500"], "would not extend this run", extended)
    refused(edac, ["--resume", extended], "pass --steps with a larger number", extended)
    # As if killed while writing the finished run's buffer: resumable, but not below its saved state.
    unfinished = os.path.join(work, "unfinished")
    shutil.copytree(extended, unfinished)
    os.remove(os.path.join(unfinished, "collect.json"))
    refused(edac, ["--resume", unfinished, "--steps", "100"], "steps this run has already done", unfinished)
    refused(edac, ["--resume", os.path.join(work, "nowhere")], "no state.safetensors", extended)
    corrupt = os.path.join(work, "corrupt")
    shutil.copytree(extended, corrupt)
    state = bytearray(read(os.path.join(corrupt, "state.safetensors")))
    state[len(state) // 2] ^= 0x40
    with open(os.path.join(corrupt, "state.safetensors"), "wb") as f:
        f.write(state)
    refused(edac, ["--resume", corrupt], "corrupt collect state", corrupt)
    subprocess.run([edac, "collect", "train", "--resume", extended, "--steps", str(STEPS)], check=True,
                   stdout=subprocess.DEVNULL)
    same_run(reference, extended, "extended from 3500 steps")
    print("OK: a finished run extended with --resume --steps equals the longer run")

    check_bf16(edac, work, reference, rng)


def check_bf16(edac, work, fp32_reference, rng):
    """--precision bf16: recorded and kept by the run, its updates really in bf16 (its policies
    differ from fp32's), and stopped-and-resumed equal to uninterrupted, as in fp32."""
    args = [*ARGS, "--precision", "bf16", "--steps", "3500"]
    reference = os.path.join(work, "bf16_reference")
    proc = subprocess.run([edac, "collect", "train", *args, "--out", reference], capture_output=True, text=True)
    if proc.returncode != 0:
        # A CPU without AVX512_BF16 or AMX: the refusal must say so, before anything is trained.
        if "this CPU has no bf16 matrix unit" not in proc.stderr or os.path.exists(os.path.join(reference, "policies")):
            fail(f"--precision bf16 failed: {proc.stderr}")
        print("bf16: this CPU has none; refused clearly: " + proc.stderr.strip())
        return
    with open(os.path.join(reference, "collect.json")) as f:
        if json.load(f).get("precision") != "bf16":
            fail("collect.json does not record precision bf16")
    policy = os.path.join("policies", "step_000002000.safetensors")
    if read(os.path.join(reference, policy)) == read(os.path.join(fp32_reference, policy)):
        fail("--precision bf16 trained the same policy as fp32: the flag did not reach the updates")
    stopped = os.path.join(work, "bf16_stopped")
    duration = json.load(open(os.path.join(reference, "collect.json")))["seconds"]
    kills = stop_and_resume([edac, "collect", "train", *args, "--out", stopped, "--overwrite"],
                            [edac, "collect", "train", "--resume", stopped],
                            lambda: os.path.exists(os.path.join(stopped, "state.safetensors")), rng,
                            max(0.2, duration * 0.6), lambda sig, out: None, stops=3)
    same_run(reference, stopped, "bf16, stopped and resumed")
    refused(edac, ["--resume", stopped, "--precision", "fp32"], "--precision cannot be changed", stopped)
    print(f"OK: bf16 recorded, unlike fp32's policies, and after {kills} stops equal to the uninterrupted run")


if __name__ == "__main__":
    main()
