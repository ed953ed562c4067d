"""safetensors files: training checkpoints resumed by `edac train --resume` (a refused one must
leave the run as it was; an accepted one must give the original's results) and actor files run
by `edac eval` and `edac act`. Mutated byte by byte, and structure by structure: metadata values,
keys, tensor shapes, dtypes, offsets, duplicate keys, non-finite weights; checkpoints also with
a valid checksum after the change (what another program could write)."""
import glob
import json
import os
import shutil
import struct
import subprocess
import sys

import harness
import mutate
from kind_text import check_answers

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
import state_file  # noqa: E402


def split(data):
    (n,) = struct.unpack("<Q", data[:8])
    return json.loads(data[8:8 + n]), data[8 + n:]


def join(header, body, raw_header=None):
    text = raw_header if raw_header is not None else json.dumps(header, separators=(",", ":")).encode()
    return struct.pack("<Q", len(text)) + text + body


def structural(rng, data, restamp):
    """One change of a safetensors file's structure; returns (bytes, description)."""
    header, body = split(data)
    meta = header.get("__metadata__", {})
    tensors = [k for k in header if k != "__metadata__"]
    choice = rng.randrange(9)
    if choice == 0 and meta:
        key = rng.choice(sorted(meta))
        meta[key] = mutate.interesting_text(rng)
        what = "metadata " + key
    elif choice == 1 and meta:
        key = rng.choice(sorted(meta))
        del meta[key]
        what = "metadata %s deleted" % key
    elif choice == 2:
        t = rng.choice(tensors)
        shape = header[t]["shape"]
        header[t]["shape"] = rng.choice([[], [0], shape + [1], [s + 1 for s in shape], [2**40, 2**40], [-1], shape[::-1]])
        what = "shape of " + t
    elif choice == 3:
        t = rng.choice(tensors)
        header[t]["dtype"] = rng.choice(["F16", "BF16", "F64", "I32", "U8", "BOOL", "f32", ""])
        what = "dtype of " + t
    elif choice == 4:
        t = rng.choice(tensors)
        a, b = header[t]["data_offsets"]
        header[t]["data_offsets"] = rng.choice([[b, a], [a, b + 4], [a + 4, b + 4], [0, 4], [a, 2**62], [-4, b]])
        what = "data_offsets of " + t
    elif choice == 5:
        t = rng.choice(tensors)
        del header[t]
        what = "tensor %s deleted" % t
    elif choice == 6:
        t = rng.choice(tensors)
        header[rng.choice(["actor.hidden.9.weight", "actor.extra", "learner.extra", t + "x"])] = dict(header[t])
        what = "an extra tensor entry"
    elif choice == 7:
        # A non-finite or out-of-range weight somewhere in the data.
        t = rng.choice(tensors)
        a, b = header[t]["data_offsets"]
        if b > a:
            i = a + 4 * rng.randrange((b - a) // 4)
            value = rng.choice([float("nan"), float("inf"), -float("inf")])
            body = body[:i] + struct.pack("<f", value) + body[i + 4:]
        what = "a non-finite value in " + t
    else:
        text = json.dumps(header, separators=(",", ":"))
        t = rng.choice(tensors)
        entry = json.dumps({t: header[t]}, separators=(",", ":"))[1:-1]
        raw = ("{" + entry + "," + text[1:]).encode()
        return join(header, body, raw), "a duplicate key " + t
    if restamp and "checksum" in meta:
        shaped = {k: (v["shape"], body[v["data_offsets"][0]:v["data_offsets"][1]])
                  for k, v in header.items() if k != "__metadata__" and isinstance(v.get("shape"), list)}
        try:
            meta["checksum"] = state_file.state_checksum(meta, shaped)
            what += " (checksum restamped)"
        except (struct.error, TypeError, ValueError, OverflowError):
            pass
    if meta:
        header["__metadata__"] = meta
    return join(header, body), what


def mutated(rng, data, restamp):
    if rng.random() < 0.4:
        return mutate.mutate_bytes(rng, data), "bytes"
    try:
        return structural(rng, data, restamp)
    except (ValueError, KeyError, IndexError, struct.error):
        return mutate.flip_bytes(rng, data), "bytes"


def small_run_args(dataset):
    return ["--algorithm", "edac", "--dataset", dataset, "--env_name", "hopper-random-v2", "--num_critics", "2",
            "--hidden_dim", "16", "--batch_size", "32", "--num_epochs", "3", "--num_updates_on_epoch", "20",
            "--eval_every", "3", "--eval_episodes", "1", "--checkpoint_every", "1", "--keep_checkpoints", "10",
            "--threads", "1", "--progress", "none"]


class CheckpointKind:
    name = "checkpoint"
    suffix = ".safetensors"

    def __init__(self, edac, repo, work, timeout):
        self.edac, self.repo, self.work, self.timeout = edac, repo, work, timeout

    def prepare(self):
        dataset = os.path.join(self.work, "hopper_random.hdf5")
        subprocess.run([self.edac, "collect", "dataset", "hopper", "random", "--size", "2000", "--out", dataset],
                       check=True, stdout=subprocess.DEVNULL)
        self.reference = os.path.join(self.work, "reference")
        subprocess.run([self.edac, "train", *small_run_args(dataset), "--run_dir", self.reference], check=True,
                       stdout=subprocess.DEVNULL)
        self.partial = os.path.join(self.work, "partial")
        shutil.copytree(self.reference, self.partial)
        last = sorted(glob.glob(os.path.join(self.partial, "checkpoints", "step_*.safetensors")))[-1]
        os.remove(last)
        os.remove(os.path.join(self.partial, "summary.json"))
        self.newest = os.path.relpath(sorted(glob.glob(os.path.join(self.partial, "checkpoints", "step_*")))[-1],
                                      self.partial)
        with open(os.path.join(self.partial, self.newest), "rb") as f:
            self.seed = f.read()
        self.expected = {n: open(os.path.join(self.reference, n), "rb").read() for n in ("metrics.jsonl", "metrics.csv")}

    def run_file(self, path, case_dir=None):
        run_dir = os.path.join(case_dir or os.path.dirname(path), "run")
        shutil.rmtree(run_dir, ignore_errors=True)
        shutil.copytree(self.partial, run_dir)
        shutil.copy(path, os.path.join(run_dir, self.newest))
        before = harness.snapshot(run_dir)
        outcome, rc, output = harness.run([self.edac, "train", "--resume", run_dir], self.timeout)
        detail = output.strip().splitlines()[-1] if output.strip() else ""
        if outcome == harness.Outcome.CLEAN and harness.snapshot(run_dir) != before:
            return harness.Outcome.CRASH, "refused, but the run directory changed: " + detail
        if outcome == harness.Outcome.ACCEPTED:
            for name, data in self.expected.items():
                with open(os.path.join(run_dir, name), "rb") as f:
                    if f.read() != data:
                        return harness.Outcome.CRASH, "accepted, but %s differs from the original run's" % name
        return outcome, detail if outcome != harness.Outcome.ACCEPTED else ""

    def run_case(self, rng, case_dir):
        data, what = mutated(rng, self.seed, restamp=rng.random() < 0.6)
        path = os.path.join(case_dir, "checkpoint.safetensors")
        with open(path, "wb") as f:
            f.write(data)
        outcome, detail = self.run_file(path, case_dir)
        return outcome, what, detail, [path]


class ActorKind:
    name = "actor"
    suffix = ".safetensors"

    def __init__(self, edac, repo, work, timeout):
        self.edac, self.repo, self.work, self.timeout = edac, repo, work, timeout

    def prepare(self):
        self.seeds = []
        for path in (os.path.join(self.repo, "policies", "hopper", "medium.safetensors"),):
            with open(path, "rb") as f:
                self.seeds.append(f.read())

    def run_file(self, path):
        worst = (harness.Outcome.ACCEPTED, "")
        outcome, rc, output = harness.run([self.edac, "eval", path, "--episodes", "1", "--json"], self.timeout)
        if outcome != harness.Outcome.ACCEPTED:
            worst = (outcome, output.strip().splitlines()[-1] if output.strip() else "")
            if outcome in (harness.Outcome.CRASH, harness.Outcome.HANG):
                return outcome, "eval: " + harness.report_tail(outcome, output)
        lines = b"[" + b", ".join([b"0.1"] * 11) + b"]\n"
        outcome, rc, output = harness.run([self.edac, "act", path], self.timeout, stdin=lines * 2)
        if outcome in (harness.Outcome.CRASH, harness.Outcome.HANG):
            return outcome, "act: " + harness.report_tail(outcome, output)
        if outcome == harness.Outcome.ACCEPTED:
            # (eval may still refuse what act runs: act needs no environment, so metadata 'env' is not read.)
            problem = check_answers(output.encode(), 2, 3)
            if problem:
                return harness.Outcome.CRASH, "act: " + problem
        return worst

    def run_case(self, rng, case_dir):
        data, what = mutated(rng, rng.choice(self.seeds), restamp=False)
        path = os.path.join(case_dir, "actor.safetensors")
        with open(path, "wb") as f:
            f.write(data)
        outcome, detail = self.run_file(path)
        return outcome, what, detail, [path]
