"""Every byte of a checkpoint and a collect state is checked before a run resumes: edits the
checksum catches, edits with a valid checksum that the field checks catch (file lengths,
metric counts, random streams, counters), older formats that still resume exactly, and
paths the run's files cannot record. A refused resume leaves every file of the run as it was.
usage: state_integrity_test.py EDAC REPO WORK"""
import glob
import hashlib
import os
import shutil
import signal
import subprocess
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import state_file  # noqa: E402

failures = []


def check(ok, what):
    print(("ok   " if ok else "FAIL ") + what)
    if not ok:
        failures.append(what)


def snapshot(folder):
    out = {}
    for root, _, files in os.walk(folder):
        for name in files:
            path = os.path.join(root, name)
            if name == ".lock":
                continue
            with open(path, "rb") as f:
                out[os.path.relpath(path, folder)] = hashlib.sha256(f.read()).hexdigest()
    return out


def run(command, timeout=300):
    p = subprocess.run(command, capture_output=True, text=True, errors="replace", timeout=timeout)
    return p.returncode, p.stdout + p.stderr


def newest(folder):
    return sorted(glob.glob(os.path.join(folder, "checkpoints", "step_*.safetensors")))[-1]


def edit_char(path, key):
    """Changes one character of metadata value `key` in place, leaving the checksum as it was."""
    with open(path, "rb") as f:
        data = bytearray(f.read())
    meta, _ = state_file.read(path)
    needle = ('"%s":"%s"' % (key, meta[key])).encode()
    at = data.find(needle)
    assert at >= 0, key
    i = at + len(key) + 4  # the value's first character
    data[i] = ord("1") if data[i] != ord("1") else ord("2")
    with open(path, "wb") as f:
        f.write(bytes(data))


def refused(name, folder, command, expect):
    """`command` must fail with a message containing `expect`, in time, changing nothing."""
    before = snapshot(folder)
    start = time.monotonic()
    try:
        rc, out = run(command, timeout=60)
    except subprocess.TimeoutExpired:
        check(False, name + ": hung")
        return
    check(rc == 1 and expect in out and "terminate called" not in out,
          "%s: refused with '%s' (exit %d, %.1f s)%s" % (name, expect, rc, time.monotonic() - start,
                                                          "" if expect in out else ": " + out.strip()[-300:]))
    check(snapshot(folder) == before, name + ": nothing in the run directory changed")


def main():
    edac, repo, work = sys.argv[1:4]
    shutil.rmtree(work, ignore_errors=True)
    os.makedirs(work)
    dataset = os.path.join(work, "hc.hdf5")
    subprocess.run([edac, "collect", "dataset", "halfcheetah", "random", "--size", "3000", "--out", dataset],
                   check=True, stdout=subprocess.DEVNULL)
    args = ["--algorithm", "edac", "--dataset", dataset, "--env_name", "halfcheetah-random-v2", "--num_critics", "2",
            "--hidden_dim", "16", "--batch_size", "32", "--num_epochs", "4", "--num_updates_on_epoch", "25",
            "--eval_every", "2", "--eval_episodes", "1", "--checkpoint_every", "1", "--keep_checkpoints", "10",
            "--threads", "1", "--progress", "none"]
    reference = os.path.join(work, "reference")
    subprocess.run([edac, "train", *args, "--run_dir", reference], check=True, stdout=subprocess.DEVNULL)

    def partial(name):
        """The reference run as it was after epoch 3: its last checkpoint removed."""
        folder = os.path.join(work, name)
        shutil.copytree(reference, folder)
        os.remove(os.path.join(folder, "checkpoints", "step_%09d.safetensors" % 100))
        os.remove(os.path.join(folder, "summary.json"))
        return folder

    def same_as_reference(folder):
        for name in ("metrics.jsonl", "metrics.csv"):
            with open(os.path.join(reference, name), "rb") as a, open(os.path.join(folder, name), "rb") as b:
                if a.read() != b.read():
                    return False
        return True

    resume = lambda folder: [edac, "train", "--resume", folder]  # noqa: E731

    # 1. One character of a field, the checksum left alone.
    for key in ("run.epoch", "run.update_in_epoch", "run.sampling_rng", "learner.log_alpha", "run.metrics_jsonl_bytes",
                "config_fingerprint", "dataset"):
        folder = partial("edit-" + key)
        edit_char(newest(folder), key)
        refused("one-character edit of " + key, folder, resume(folder), "corrupt checkpoint")

    # 2. Edits with a valid checksum (another program's, or an older edac's): the fields' checks.
    def restamped(name, change, expect):
        folder = partial(name)
        path = newest(folder)
        meta, tensors = state_file.read(path)
        change(meta)
        state_file.write(path, meta, tensors)
        refused(name, folder, resume(folder), expect)

    size = lambda n: os.path.getsize(os.path.join(reference, n))  # noqa: E731
    for key, file in (("run.metrics_jsonl_bytes", "metrics.jsonl"), ("run.metrics_csv_bytes", "metrics.csv"),
                      ("run.timing_bytes", "timing.jsonl"), ("run.events_bytes", "events.out.tfevents.edac")):
        for value in ("0", "-1", str(size(file) + 1000), "7"):
            restamped("%s = %s" % (key, value), lambda m, k=key, v=value: m.__setitem__(k, v), file)
    restamped("run.metric_sums one entry short",
              lambda m: m.__setitem__("run.metric_sums", m["run.metric_sums"].split("],", 1)[1].join(["[", ""])),
              "run.metric_sums")
    restamped("run.sampling_rng all zeros",
              lambda m: m.__setitem__("run.sampling_rng", ":".join(["0" * 16] * 4 + m["run.sampling_rng"].split(":")[4:])),
              "all zero")
    restamped("run.epoch out of step with the updates", lambda m: m.__setitem__("run.epoch", "1"), "run.updates")
    # An optimiser the learner steps on every update, its counter reset: Adam's bias correction
    # would restart mid-run (a fuzz finding: it trained, then failed when saving).
    for optimizer in ("actor", "critics", "log_alpha"):
        restamped("learner.optim.%s.step = 0" % optimizer,
                  lambda m, o=optimizer: m.__setitem__("learner.optim.%s.step" % o, "0"), "steps it on every update")
    restamped("run.epoch with a leading space", lambda m: m.__setitem__("run.epoch", " 3"), "not an integer")
    restamped("run.epoch in hexadecimal", lambda m: m.__setitem__("run.epoch", "0x3"), "not an integer")
    restamped("learner.log_alpha not a float's bits", lambda m: m.__setitem__("learner.log_alpha", "3ff0000000000001"),
              "float32")
    restamped("learner.log_alpha with a sign", lambda m: m.__setitem__("learner.log_alpha", "-" + m["learner.log_alpha"][1:]),
              "hexadecimal")

    # 3. An unedited partial run resumes to the reference's files; so does a v1 checkpoint.
    folder = partial("plain")
    rc, out = run(resume(folder))
    check(rc == 0 and same_as_reference(folder), "an unedited checkpoint resumes exactly" + ("" if rc == 0 else ": " + out))
    folder = partial("legacy-v1")
    path = newest(folder)
    meta, tensors = state_file.read(path)
    meta["format"] = "edac-checkpoint-v1"
    meta["checksum"] = state_file.tensor_checksum(tensors)
    state_file.write(path, meta, tensors, restamp=False)
    rc, out = run(resume(folder))
    check(rc == 0 and "edac-checkpoint-v1" in out and same_as_reference(folder),
          "an edac-checkpoint-v1 checkpoint resumes exactly, with a note" + ("" if rc == 0 else ": " + out))
    with open(os.path.join(folder, "checkpoints", "step_%09d.safetensors" % 100), "rb") as f:
        check(b'"format":"edac-checkpoint-v2"' in f.read(), "its next checkpoint is written as edac-checkpoint-v2")
    # A v1 checkpoint's metadata is outside its checksum: the field checks still hold.
    folder = partial("legacy-v1-edit")
    path = newest(folder)
    meta, tensors = state_file.read(path)
    meta["format"] = "edac-checkpoint-v1"
    meta["run.metrics_jsonl_bytes"] = "0"
    meta["checksum"] = state_file.tensor_checksum(tensors)
    state_file.write(path, meta, tensors, restamp=False)
    refused("a v1 checkpoint with run.metrics_jsonl_bytes = 0", folder, resume(folder), "metrics.jsonl")

    # 4. --overwrite removes what a run writes, by name, and nothing else.
    folder = partial("overwrite")
    with open(os.path.join(folder, "checkpoints", "notes.txt"), "w") as f:
        f.write("mine\n")
    rc, out = run([edac, "train", *args, "--num_epochs", "1", "--run_dir", folder, "--overwrite"])
    left = sorted(os.listdir(os.path.join(folder, "checkpoints")))
    check(rc == 0 and "notes.txt" in left and "step_%09d.safetensors" % 75 not in left,
          "--overwrite keeps checkpoints/notes.txt and removes the old step files: " + ", ".join(left))

    # 5. Paths the run's files cannot record are refused before anything is made.
    for name, flag, value in (("a run_dir with a byte that is not UTF-8", "--run_dir", os.path.join(work, "bad\udcff")),
                              ("a dataset path with a newline", "--dataset", os.path.join(work, "hc\n.hdf5"))):
        extra = [flag, value] + ([] if flag == "--run_dir" else ["--run_dir", os.path.join(work, "newline-run")])
        command = [os.fsencode(a) for a in [edac, "train", *args, *extra]]
        p = subprocess.run(command, capture_output=True, timeout=60)
        message = (p.stdout + p.stderr).decode("utf-8", "replace")
        made = os.path.exists(os.fsencode(value)) if flag == "--run_dir" else os.path.exists(os.path.join(work, "newline-run"))
        check(p.returncode == 1 and ("not UTF-8" in message or "control character" in message) and not made,
              name + " is refused before training: " + message.strip()[-200:])

    # 6. A stop signal while a run is still loading ends it at once, changing nothing.
    folder = partial("signal")
    before = snapshot(folder)
    proc = subprocess.Popen(resume(folder), stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    time.sleep(0.02)
    proc.send_signal(signal.SIGINT)
    try:
        proc.communicate(timeout=20)
        check(proc.returncode in (-signal.SIGINT, 128 + signal.SIGINT), "SIGINT while resuming stops it (exit %d)" % proc.returncode)
        if proc.returncode == -signal.SIGINT:
            check(snapshot(folder) == before, "SIGINT before the loop changed nothing")
    except subprocess.TimeoutExpired:
        proc.kill()
        check(False, "SIGINT while resuming: still running after 20 s")

    # 7. Collect states: the same codec, the same checks.
    def collect(folder, steps, *extra):
        return [edac, "collect", "train", "halfcheetah", "--steps", str(steps), "--seed", "3", "--threads", "1",
                "--start-steps", "300", "--checkpoint-every", "500", "--state-every", "500", "--eval-episodes", "1",
                "--hidden", "16,16", "--dataset-rows", "2000", "--out", folder, *extra]

    collect_reference = os.path.join(work, "collect-reference")
    subprocess.run(collect(collect_reference, 3000), check=True, stdout=subprocess.DEVNULL)
    collect_partial = os.path.join(work, "collect-partial")
    subprocess.run(collect(collect_partial, 2000), check=True, stdout=subprocess.DEVNULL)

    def collect_copy(name):
        folder = os.path.join(work, name)
        shutil.copytree(collect_partial, folder)
        return folder, os.path.join(folder, "state.safetensors")

    extend = lambda folder: [edac, "collect", "train", "--resume", folder, "--steps", "3000"]  # noqa: E731
    folder, path = collect_copy("collect-edit")
    edit_char(path, "run.step")
    refused("collect state: one-character edit of run.step", folder, extend(folder), "corrupt collect state")
    folder, path = collect_copy("collect-episode")
    meta, tensors = state_file.read(path)
    meta["run.episode"] = str(int(meta["run.episode"]) + 1)
    state_file.write(path, meta, tensors)
    refused("collect state: run.episode out of step with its buffer", folder, extend(folder), "ended episodes")
    folder, path = collect_copy("collect-log")
    meta, tensors = state_file.read(path)
    meta["run.log_bytes"] = "0"
    state_file.write(path, meta, tensors)
    refused("collect state: run.log_bytes = 0", folder, extend(folder), "run.log_bytes")
    folder, path = collect_copy("collect-v2")
    meta, tensors = state_file.read(path)
    meta["format"] = "edac-collect-state-v2"
    meta["checksum"] = state_file.tensor_checksum(tensors)
    state_file.write(path, meta, tensors, restamp=False)
    rc, out = run(extend(folder))
    same = rc == 0
    for name in ["buffer.hdf5"] + sorted(os.listdir(os.path.join(collect_reference, "policies"))):
        rel = name if name == "buffer.hdf5" else os.path.join("policies", name)
        with open(os.path.join(collect_reference, rel), "rb") as a, open(os.path.join(folder, rel), "rb") as b:
            same = same and a.read() == b.read()
    check(same, "an edac-collect-state-v2 state resumes to the very same policies and buffer" + ("" if rc == 0 else ": " + out))

    print("%d failures" % len(failures))
    sys.exit(1 if failures else 0)


if __name__ == "__main__":
    main()
