"""edac dashboard's server as a user's browser meets it: the runs table's rows and states, curve
data with a half-written line skipped and the published score as its reference, 400s naming the
valid names, every traversal attempt a 404, the sweeps and reports listed and a report read
(never one outside the runs folder), 50 clients at once for 10 s, a port in use named, and
nothing in the runs folder changed.

    server_test.py EDAC WORK
"""
import json
import os
import shutil
import signal
import subprocess
import sys
import threading
import time

sys.path.insert(0, os.path.dirname(__file__))
import fixture  # noqa: E402
from fixture import check, get, get_json, request, start  # noqa: E402


def main():
    edac, work = sys.argv[1], sys.argv[2]
    runs = fixture.make(edac, work)
    # A report folder outside the runs folder, reached by a symlink: never listed nor read.
    outside_report = os.path.join(work, "outside", "report")
    shutil.copytree(os.path.join(runs, "sweep", "report"), outside_report)
    os.symlink(outside_report, os.path.join(runs, "linked-report"))
    lock = fixture.hold_lock(runs)
    before = fixture.snapshot(work)
    server, port = start(edac, runs)
    try:
        # The runs table: every run, nested ones found, damaged ones named with their reason.
        status, table = get_json(port, "/api/runs")
        check(status == 200, f"/api/runs status {status}")
        rows = {r["id"]: r for r in table["runs"]}
        check(sorted(rows) == ["broken", "orphan", "sweep/n10-seed0", "sweep/n10-seed1", "sweep/n20-seed0", "trained"],
              f"runs found: {sorted(rows)} (the symlinked 'linked' must not be one)")
        check(rows["sweep/n10-seed0"]["state"] == "finished", f"finished run: {rows['sweep/n10-seed0']['state']}")
        check(rows["sweep/n10-seed0"]["num_critics"] == "10" and rows["sweep/n10-seed1"]["train_seed"] == "1",
              "config columns")
        check(rows["sweep/n10-seed0"]["best_score"] == 40.0 and rows["sweep/n10-seed0"]["updates_done"] == 4000,
              f"scores and progress: {rows['sweep/n10-seed0']}")
        live = rows["sweep/n20-seed0"]
        check(live["state"] == "running" and live["eta_s"] == 20.0 and live["updates_per_s"] == 100.0,
              f"a running run, 2000 updates left at 100/s: {live['state']} ETA {live['eta_s']}")
        check(rows["sweep/n20-seed0"]["updates_done"] == 2000 and rows["sweep/n20-seed0"]["updates_planned"] == 4000,
              "a run part-way: 2000 of 4000 updates (its half-written third line skipped)")
        for bad in ("broken", "orphan"):
            check(rows[bad]["state"] == "unreadable" and rows[bad]["reason"], f"{bad}: {rows[bad]['state']} {rows[bad]['reason']!r}")
        check("normalized_score" in table["metrics"] and "epoch" not in table["metrics"], f"metrics {table['metrics']}")
        check("num_critics" in table["group_keys"], "group keys")

        # Curves: one group per run, the half-written line skipped; grouped: mean and population std.
        status, curves = get_json(port, "/api/curves?metric=normalized_score&run=sweep/n20-seed0")
        check(status == 200 and [p["mean"] for p in curves["groups"][0]["points"]] == [5.0, 15.0],
              f"curve of a run being written: {curves}")
        status, curves = get_json(port, "/api/curves?metric=normalized_score&group_by=num_critics"
                                        "&run=sweep/n10-seed0&run=sweep/n10-seed1&run=sweep/n20-seed0")
        groups = {g["name"]: g for g in curves.get("groups", [])}
        check(sorted(groups) == ["num_critics=10", "num_critics=20"], f"groups {sorted(groups)}")
        first = groups["num_critics=10"]["points"][0]
        check(first == {"update": 1000, "mean": 15.0, "std": 5.0, "n": 2}, f"mean ± std across seeds: {first}")
        with open(os.path.join(runs, "sweep", "n20-seed0", "metrics.jsonl"), "a") as f:
            f.write(fixture.metrics_line(3, 99.0)[25:])  # the line completed
        status, curves = get_json(port, "/api/curves?metric=normalized_score&run=sweep/n20-seed0")
        check([p["mean"] for p in curves["groups"][0]["points"]] == [5.0, 15.0, 99.0], "the completed line is read")

        # Unknown names: 400 with the valid ones.
        # The paper's score of the runs' task (EDAC on halfcheetah-random) as the figure's
        # reference; none for another metric.
        status, curves = get_json(port, "/api/curves?metric=normalized_score&group_by=num_critics")
        check([(r["label"], r["value"]) for r in curves.get("references", [])] == [("paper edac 28.4", 28.4)],
              f"published reference: {curves.get('references')}")
        status, curves = get_json(port, "/api/curves?metric=q_mean")
        check(status == 200 and curves.get("references") == [], f"no reference for q_mean: {curves.get('references')}")

        # The report page: the sweep's report folder listed (not the symlinked one), its tables'
        # numbers and its figure with the published score; unknown or outside ids are 400s.
        status, listing = get_json(port, "/api/sweeps")
        check(status == 200 and [(x["id"], x["report"], x["manifest"]) for x in listing["sweeps"]] == [("sweep/report", True, False)],
              f"sweeps and reports: {listing}")
        status, view = get_json(port, "/api/report?id=sweep/report")
        cells = {c["group"]: c for c in view.get("report", {}).get("cells", [])}
        check(status == 200 and sorted(cells) == ["10", "20"] and cells["10"]["last"] == {"mean": 45.0, "std": 5.0, "n": 2}
              and cells["10"]["published"]["paper"]["mean"] == 28.4, f"report cells: {status} {cells}")
        figure = view.get("figures", [{}])[0]
        check(figure.get("task") == "halfcheetah-random" and [g["name"] for g in figure["data"]["groups"]] == ["num_critics=10", "num_critics=20"]
              and [p["mean"] for p in figure["data"]["groups"][0]["points"]] == [15.0, 25.0, 35.0, 45.0]
              and [r["label"] for r in figure["data"]["references"]] == ["paper edac 28.4"], f"report figure: {figure}")
        for query in ["id=sweep", "id=nope", "id=linked-report", "id=../outside/report", "id=%2e%2e%2foutside%2freport",
                      "id=" + outside_report, "id=sweep/report/..", "id=sweep/./report", "id="]:
            status, body = get(port, "/api/report?" + query)
            check(status == 400 and b"edac-report" not in body and json.loads(body).get("error"), f"/api/report?{query}: {status} {body[:120]!r}")

        status, err = get_json(port, "/api/curves?metric=normalised_score")
        check(status == 400 and "normalized_score" in err.get("valid", []) and "did you mean" in err["error"],
              f"unknown metric: {status} {err}")
        status, err = get_json(port, "/api/curves?metric=normalized_score&group_by=critics")
        check(status == 400 and "num_critics" in err.get("valid", []), f"unknown group key: {status} {err}")
        status, err = get_json(port, "/api/curves?metric=normalized_score&run=nope")
        check(status == 400 and "sweep/n10-seed0" in err.get("valid", []), f"unknown run: {status} {err}")

        # The pose figure's forward kinematics: hopper's thigh turned a quarter turn puts the knee
        # level with the hip, 0.45 m (the thigh's length) away; bad joints and values are 400s.
        status, view = get_json(port, "/api/pose?env=hopper&thigh_joint=-1.5707963267948966")
        knee = {j["name"]: j["anchor"] for j in view.get("joints", [])}.get("leg_joint", [0, 0])
        check(status == 200 and abs(knee[1] - 1.05) < 1e-9 and abs(abs(knee[0]) - 0.45) < 1e-9, f"hopper's knee: {knee}")
        check([c["name"] for c in view["controls"]] == ["thigh_joint", "leg_joint", "foot_joint"], "hopper's joints")
        for query, expected in [("env=hopper&thigh_joint=x", "not a finite number"), ("env=hopper&thigh_joint=nan", "not a finite"),
                                ("env=hopper&knee=1", "unknown joint"), ("env=hopper&rootx=1", "unknown joint"),
                                ("env=cheetah", "unknown environment"), ("", "no env")]:
            status, err = get_json(port, "/api/pose?" + query)
            check(status == 400 and expected in err.get("error", ""), f"/api/pose?{query}: {status} {err}")

        # The rollout viewer: a real checkpoint's episode, a frame and a step per env step, the
        # three critics' Q in order; the same seed gives the same episode; bad names refused.
        status, ro = get_json(port, "/api/rollout?run=trained&seed=3")
        check(status == 200 and ro["checkpoint"] == "best.safetensors" and ro["critics"] == 3 and ro["length"] == 1000
              and len(ro["frames"]) == 1000 and len(ro["steps"]) == 1000, f"rollout: {status} {str(ro)[:200]}")
        check(all(s["q_min"] <= s["q_mean"] <= s["q_max"] for s in ro["steps"]), "Q min <= mean <= max at every step")
        check(abs(sum(s["reward"] for s in ro["steps"]) - ro["return"]) < 1e-6, "the rewards add up to the return")
        check(len(ro["frames"][0]["geoms"]) == 4 * len(ro["geoms"]) and ro["frames"][0] != ro["frames"][-1], "frames move")
        name = rows["trained"]["checkpoints"][-1]
        status, again = get_json(port, f"/api/rollout?run=trained&seed=3&checkpoint={name}")
        check(status == 200 and again["checkpoint"] == name, f"a named checkpoint: {status}")
        check(get_json(port, "/api/rollout?run=trained&seed=3")[1] == ro, "the same seed rolls out the same episode")
        for query, code in [("run=nope", 400), ("run=trained&seed=-1", 400), ("run=trained&seed=x", 400),
                            ("run=trained&checkpoint=../config.yaml", 404), ("run=trained&checkpoint=nope.safetensors", 404),
                            ("run=sweep/n10-seed0", 404), ("run=broken", 400)]:
            status, err = get_json(port, "/api/rollout?" + query)
            check(status == code and err.get("error"), f"/api/rollout?{query}: {status} {err}")

        # The critics panel: each critic along action dimension 2 at dataset row 5, the dataset's
        # own action among the points, min and mean from the critics' values.
        status, cp = get_json(port, "/api/critics?run=trained&row=5&dim=2")
        pts = cp.get("points", [])
        check(status == 200 and cp["critics"] == 3 and len(pts) == 42 and any(p["action"] == cp["dataset_action"] for p in pts),
              f"critics panel: {status} {str(cp)[:200]}")
        check(all(p["min"] == min(p["q"]) and abs(p["mean"] - sum(p["q"]) / 3) < 1e-12 for p in pts), "min and mean of the critics")
        for query, expected in [("run=trained&row=99999", "not in the dataset"), ("run=trained&dim=6", "not one of"),
                                ("run=trained&row=x", "not an integer"), ("run=nope", "unknown run")]:
            status, err = get_json(port, "/api/critics?" + query)
            check(status == 400 and expected in err.get("error", ""), f"/api/critics?{query}: {status} {err}")

        # Files: a run's own file served as it is; every way out is a 404 that says nothing.
        status, body = get(port, "/files/sweep/n10-seed0/summary.json")
        check(status == 200 and json.loads(body)["status"] == "finished", f"a run's file: {status}")
        secret = os.path.join(work, "outside", "secret.txt")
        for path in ["/files/../outside/secret.txt", "/files/%2e%2e/outside/secret.txt", "/files/%2E%2E%2Foutside%2Fsecret.txt",
                     "/files/sweep/n10-seed0/../../../outside/secret.txt", "/files/sweep/%2e%2e/%2e%2e/outside/secret.txt",
                     "/files/" + secret, "/files/%2F" + secret.lstrip("/").replace("/", "%2F"), "/files//etc/passwd",
                     "/files/sweep/n10-seed0/leak.txt", "/files/linked/config.yaml", "/files/sweep/./n10-seed0/summary.json",
                     "/files/sweep/n10-seed0", "/files/sweep\\..\\..\\outside\\secret.txt", "/files/sweep/n10-seed0/%00summary.json",
                     "/files/broken/../../outside/secret.txt", "/../outside/secret.txt", "/files/", "/nothing"]:
            status, body = get(port, path)
            check(status == 404 and fixture.SECRET.encode() not in body, f"{path}: {status} {body[:80]!r}")

        # A range of a file is a 206 with exactly those bytes (a 200 would read as the whole file).
        with open(os.path.join(runs, "sweep", "n10-seed0", "metrics.jsonl"), "rb") as f:
            whole = f.read()
        status, headers, part = request(port, "GET", "/files/sweep/n10-seed0/metrics.jsonl", headers={"Range": "bytes=5-24"})
        check(status == 206 and part == whole[5:25] and headers.get("Content-Range") == f"bytes 5-24/{len(whole)}",
              f"a range request: {status} {headers.get('Content-Range')} {part!r}")
        status, _, full = request(port, "GET", "/files/sweep/n10-seed0/metrics.jsonl")
        check(status == 200 and full == whole, f"the whole file, streamed: {status}, {len(full)} of {len(whole)} bytes")

        # POST /api/curves: the run ids in a JSON body, for more runs than a URL holds.
        ids = ["sweep/n10-seed0", "sweep/n10-seed1", "sweep/n20-seed0"]
        status, _, body = request(port, "POST", "/api/curves", json.dumps({"metric": "normalized_score", "group_by": "num_critics",
                                                                            "runs": ids}), {"Content-Type": "application/json"})
        posted = json.loads(body)
        _, got = get_json(port, "/api/curves?metric=normalized_score&group_by=num_critics&" + "&".join(f"run={i}" for i in ids))
        check(status == 200 and posted == got, f"POST /api/curves answers as GET does: {status} {body[:200]!r}")
        for payload, expected in [("[1]", "not a JSON object"), ('{"runs": "a"}', '"runs" must be a list'),
                                  ('{"metric": 3}', '"metric" must be a string'), ('{"metrc": "x"}', 'unknown key "metrc"'),
                                  ('{"metric": "normalized_score", "runs": ["nope"]}', "unknown run 'nope'")]:
            status, _, body = request(port, "POST", "/api/curves", payload, {"Content-Type": "application/json"})
            check(status == 400 and expected in json.loads(body).get("error", ""), f"POST /api/curves {payload}: {status} {body!r}")

        # On 127.0.0.1 the dashboard answers only a loopback Host (not a rebound name), on any port (an SSH tunnel's).
        status, body = get(port, "/api/runs", headers={"Host": "attacker.example:8787"})
        check(status == 403 and b"Host" in body, f"a foreign Host header: {status} {body[:100]!r}")
        for host in ["localhost:9000", f"127.0.0.1:{port}", "localhost"]:
            status, _ = get(port, "/api/runs", headers={"Host": host})
            check(status == 200, f"Host {host}: {status}")

        # 50 clients at once for 10 s: every request answered.
        answered, errors = [0] * 50, []
        stop_at = time.time() + 10

        def client(i):
            paths = ["/api/runs", "/api/curves?metric=normalized_score&group_by=num_critics", "/", "/assets/dashboard.js"]
            k = 0
            while time.time() < stop_at:
                try:
                    status, _ = get(port, paths[(i + k) % len(paths)], timeout=20)
                    if status != 200:
                        errors.append(f"client {i}: status {status}")
                    answered[i] += 1
                except Exception as e:  # noqa: BLE001 - any failure is the finding
                    errors.append(f"client {i}: {e!r}")
                k += 1

        threads = [threading.Thread(target=client, args=(i,)) for i in range(50)]
        for t in threads:
            t.start()
        for t in threads:
            t.join()
        print(f"50 clients for 10 s: {sum(answered)} answers, fewest per client {min(answered)}, {len(errors)} errors")
        check(not errors and min(answered) > 0, f"concurrent clients: {errors[:5]}")

        # A second dashboard on the same port: a clear error naming it.
        second = subprocess.run([edac, "dashboard", "--runs", runs, "--port", str(port)], capture_output=True, text=True,
                                timeout=20)
        check(second.returncode == 1 and f"port {port}" in second.stderr and "in use" in second.stderr,
              f"port in use: {second.returncode} {second.stderr!r}")
        missing = subprocess.run([edac, "dashboard", "--runs", os.path.join(work, "no-such")], capture_output=True,
                                 text=True, timeout=20)
        check(missing.returncode == 1 and "no-such" in missing.stderr, f"missing runs folder: {missing.stderr!r}")
    finally:
        server.send_signal(signal.SIGINT)
        try:
            code = server.wait(timeout=10)
        except subprocess.TimeoutExpired:
            server.kill()
            code = "hung"
    lock.close()
    check(code == 0, f"Ctrl-C ends the dashboard with 0, got {code}")
    after = fixture.snapshot(work)
    completed = os.path.join(runs, "sweep", "n20-seed0", "metrics.jsonl")  # the test's own append
    before.pop(completed), after.pop(completed)
    check(before == after, "the runs folder is as it was: the dashboard wrote nothing")
    check_sweep_folder(edac, work)
    fixture.exit_with_failures()
    print("dashboard server: all checks passed")


def check_sweep_folder(edac, work):
    """A real sweep (edac sweep, one tiny run) with its report inside it, as the docs suggest
    (edac report SWEEP --out SWEEP/report): the sweep listed with its run's state and its report."""
    root = os.path.join(work, "sweeps")
    os.makedirs(root)
    spec = os.path.join(work, "tiny.yaml")
    with open(spec, "w") as f:
        f.write(f"name: tiny\nbase:\n  dataset: {os.path.join(work, 'data', 'hc.hdf5')}\n  env_name: halfcheetah-random-v2\n"
                "  num_critics: 2\n  hidden_dim: 16\n  num_epochs: 1\n  num_updates_on_epoch: 10\n  eval_every: 1\n"
                "  eval_episodes: 1\n  threads: 1\ngrid:\n  train_seed: [0]\n")
    sweep = os.path.join(root, "tiny")
    for args in (["sweep", spec, "--dir", sweep, "--jobs", "1"], ["report", sweep, "--out", os.path.join(sweep, "report")]):
        r = subprocess.run([edac, *args], capture_output=True, text=True, timeout=120)
        check(r.returncode == 0, f"edac {' '.join(args)}: {r.stdout} {r.stderr}")
    # A run of the sweep's manifest without its folder yet (a sweep stopped before it started):
    # pending, as edac sweep status counts it.
    with open(os.path.join(sweep, "manifest.json")) as f:
        manifest = json.load(f)
    planned = dict(manifest["runs"][0], id="later", run_dir="runs/later")
    manifest["runs"].append(planned)
    with open(os.path.join(sweep, "manifest.json"), "w") as f:
        json.dump(manifest, f)
    # A run folder whose name is not UTF-8 (a Latin-1 name): its id spells the byte as \xe9, and
    # that id names it in the API and in /files/.
    latin = os.path.join(root.encode(), b"caf\xe9")
    shutil.copytree(os.path.join(sweep, "runs", os.listdir(os.path.join(sweep, "runs"))[0]).encode(), latin)
    server, port = start(edac, root)
    try:
        status, listing = get_json(port, "/api/sweeps")
        entries = {x["id"]: x for x in listing.get("sweeps", [])}
        tiny = entries.get("tiny", {})
        check(status == 200 and sorted(entries) == ["tiny", "tiny/report"] and tiny.get("manifest") and not tiny.get("report")
              and tiny.get("runs") == 2 and tiny.get("states") == {"finished": 1, "pending": 1}
              and tiny.get("reports") == ["tiny/report"], f"a sweep folder with its report and a pending run: {listing}")
        check(isinstance(entries.get("tiny/report", {}).get("report_time"), str), f"the report's time: {entries.get('tiny/report')}")
        status, table = get_json(port, "/api/runs")
        ids = [r["id"] for r in table["runs"]]
        check("caf\\xe9" in ids, f"the Latin-1 folder's id: {ids}")
        status, curves = get_json(port, "/api/curves?metric=normalized_score&run=caf%5Cxe9")
        check(status == 200 and len(curves.get("groups", [])) == 1, f"its curve by that id: {status} {str(curves)[:200]}")
        status, body = get(port, "/files/caf%5Cxe9/config.yaml")
        check(status == 200 and b"num_critics" in body, f"its file by that id: {status} {body[:80]!r}")
        status, view = get_json(port, "/api/report?id=tiny/report")
        check(status == 200 and len(view["report"]["cells"]) == 1 and view["figures"][0]["task"] == "halfcheetah-random",
              f"the sweep's report: {status} {str(view)[:300]}")
    finally:
        server.send_signal(signal.SIGINT)
        server.wait(timeout=10)


main()
