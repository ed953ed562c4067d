"""A runs folder for the dashboard's tests, written the way `edac train` writes its runs.

    runs/sweep/n10-seed0   EDAC, num_critics 10, finished, 4 epochs (scores 10, 20, 30, 40)
    runs/sweep/n10-seed1   the same with seed 1 (scores 20, 30, 40, 50)
    runs/sweep/n20-seed0   num_critics 20, 2 of 4 epochs and a half-written third line; "running"
                           while a test holds the flock of its .lock, as `edac train` does
    runs/sweep/report      `edac report` of those three runs grouped by num_critics (report.json, curves.json, ...)
    runs/trained           a real EDAC run (3 critics of width 32, 40 updates on 2000 random rows): checkpoints
    runs/broken            config.yaml that is not YAML: "unreadable: ..."
    runs/orphan            metrics.jsonl without config.yaml: "unreadable: ..."
    outside/secret.txt     a file beside the runs folder, never served
    runs/sweep/n10-seed0/leak.txt -> outside/secret.txt, runs/linked -> outside/run (symlinks out)

The config files come from `edac train --print-config`, so they are what a run records.
"""
import http.client
import json
import os
import re
import subprocess
import sys

UPDATES_PER_EPOCH = 1000
RUNS = {  # id under runs/ -> (num_critics, seed, normalized scores per epoch, finished)
    "sweep/n10-seed0": (10, 0, [10.0, 20.0, 30.0, 40.0], True),
    "sweep/n10-seed1": (10, 1, [20.0, 30.0, 40.0, 50.0], True),
    "sweep/n20-seed0": (20, 0, [5.0, 15.0], False),
}
SECRET = "not for the dashboard\n"


def metrics_line(epoch, score):
    return json.dumps({"epoch": epoch, "updates": epoch * UPDATES_PER_EPOCH, "critic_loss": 1.0 / epoch,
                       "q_mean": 10.0 * epoch, "normalized_score": score}) + "\n"


def make(edac, work):
    """Writes the fixture under `work` (removed first); returns the runs folder."""
    subprocess.run(["rm", "-rf", work], check=True)
    runs = os.path.join(work, "runs")
    for run_id, (critics, seed, scores, finished) in RUNS.items():
        d = os.path.join(runs, run_id)
        os.makedirs(d)
        config = subprocess.run(
            [edac, "train", "--preset", "edac/halfcheetah-random", "--print-config", "--num_critics", str(critics),
             "--train_seed", str(seed), "--num_epochs", "4", "--num_updates_on_epoch", str(UPDATES_PER_EPOCH),
             "--run_dir", d],
            check=True, capture_output=True, text=True).stdout
        with open(os.path.join(d, "config.yaml"), "w") as f:
            f.write(config)
        with open(os.path.join(d, "metrics.jsonl"), "w") as f:
            for epoch, score in enumerate(scores, 1):
                f.write(metrics_line(epoch, score))
            if not finished:
                f.write(metrics_line(len(scores) + 1, 99.0)[:25])  # a line being written now
        with open(os.path.join(d, "timing.jsonl"), "w") as f:
            for epoch in range(1, len(scores) + 1):
                f.write(json.dumps({"epoch": epoch, "updates": epoch * UPDATES_PER_EPOCH, "updates_per_s": 100.0,
                                    "wall_s": 10.0 * epoch}) + "\n")
        if not finished:
            open(os.path.join(d, ".lock"), "w").close()  # the lock file a training run holds
        if finished:
            with open(os.path.join(d, "summary.json"), "w") as f:
                json.dump({"status": "finished", "updates": len(scores) * UPDATES_PER_EPOCH}, f)
    # The sweep's report, by edac report itself, where the dashboard's report page finds it.
    subprocess.run([edac, "report", *(os.path.join(runs, r) for r in RUNS), "--group-by", "num_critics",
                    "--out", os.path.join(runs, "sweep", "report")], check=True, capture_output=True)
    data = os.path.join(work, "data", "hc.hdf5")
    subprocess.run([edac, "collect", "dataset", "halfcheetah", "random", "--size", "2000", "--seed", "1", "--out", data],
                   check=True, capture_output=True)
    subprocess.run([edac, "train", "--dataset", data, "--env_name", "halfcheetah-random-v2", "--num_critics", "3",
                    "--hidden_dim", "32", "--num_epochs", "2", "--num_updates_on_epoch", "20", "--eval_every", "1",
                    "--eval_episodes", "1", "--threads", "1", "--progress", "none", "--run_dir", os.path.join(runs, "trained")],
                   check=True, capture_output=True)
    os.makedirs(os.path.join(runs, "broken"))
    with open(os.path.join(runs, "broken", "config.yaml"), "w") as f:
        f.write("num_critics: [unclosed\n")
    os.makedirs(os.path.join(runs, "orphan"))
    with open(os.path.join(runs, "orphan", "metrics.jsonl"), "w") as f:
        f.write(metrics_line(1, 1.0))
    outside = os.path.join(work, "outside")
    os.makedirs(os.path.join(outside, "run"))
    with open(os.path.join(outside, "secret.txt"), "w") as f:
        f.write(SECRET)
    with open(os.path.join(outside, "run", "config.yaml"), "w") as f:
        f.write(SECRET)
    os.symlink(os.path.join(outside, "secret.txt"), os.path.join(runs, "sweep", "n10-seed0", "leak.txt"))
    os.symlink(os.path.join(outside, "run"), os.path.join(runs, "linked"))
    return runs


def start(edac, runs, port="0"):
    p = subprocess.Popen([edac, "dashboard", "--runs", runs, "--port", port], stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE, text=True)
    line = p.stdout.readline()
    m = re.search(r"http://127\.0\.0\.1:(\d+)/", line)
    if not m:
        p.kill()
        sys.exit(f"the dashboard did not start: {line!r} {p.stderr.read()!r}")
    return p, int(m.group(1))


def request(port, method, path, body=None, headers=None, timeout=10):
    """(status, response headers, body bytes) of one request."""
    c = http.client.HTTPConnection("127.0.0.1", port, timeout=timeout)
    c.request(method, path, body=body, headers=headers or {})  # the path as written: no ".." folding
    r = c.getresponse()
    data = r.read()
    c.close()
    return r.status, dict(r.getheaders()), data


def get(port, path, timeout=10, headers=None):
    status, _, body = request(port, "GET", path, headers=headers, timeout=timeout)
    return status, body


def get_json(port, path):
    status, body = get(port, path)
    return status, json.loads(body)


def hold_lock(runs):
    """Holds the n20-seed0 run's lock as a training process would; returns the open file."""
    import fcntl
    f = open(os.path.join(runs, "sweep", "n20-seed0", ".lock"))
    fcntl.flock(f, fcntl.LOCK_EX | fcntl.LOCK_NB)
    return f


def snapshot(folder):
    """Every file's bytes and mtime under `folder` (symlinks as their targets' names)."""
    out = {}
    for dirpath, dirnames, filenames in os.walk(folder):
        for name in dirnames + filenames:
            p = os.path.join(dirpath, name)
            if os.path.islink(p):
                out[p] = ("link", os.readlink(p))
            elif os.path.isfile(p):
                with open(p, "rb") as f:
                    out[p] = (f.read(), os.stat(p).st_mtime_ns)
    return out


failures = []  # what check() found wrong, for the test's exit status


def check(condition, what):
    """Records and prints a failed expectation; the test goes on to check the rest."""
    if not condition:
        failures.append(what)
        print("FAIL:", what, flush=True)


def exit_with_failures():
    if failures:
        sys.exit(f"{len(failures)} failures")


if __name__ == "__main__":  # fixture.py EDAC WORK: for the browser test (Node)
    print(make(sys.argv[1], sys.argv[2]))
