"""edac.train runs `edac train` in-process: the same metrics.jsonl and checkpoints as the CLI for
the same config, a per-epoch callback with metrics.jsonl's rows, and Ctrl-C checkpointing and
stopping the run as SIGINT does, with an exact resume."""
import json
import os
import pathlib
import signal
import sys
import threading
import time

import numpy as np
import pytest

import edac
from conftest import SOURCE_DIR, run_edac

sys.path.insert(0, os.path.join(SOURCE_DIR, "tests"))
import state_file  # noqa: E402  (the tests' reader of checkpoints)

EPOCHS, UPDATES = 4, 40


@pytest.fixture(scope="module")
def config(work):
    dataset = work / "hc_medium.hdf5"
    if not dataset.exists():
        run_edac("collect", "dataset", "halfcheetah", "medium", "--size", 3000, "--seed", 1, "--out", dataset)
    return {"algorithm": "edac", "dataset": str(dataset), "env_name": "halfcheetah-medium-v2", "num_critics": 3,
            "hidden_dim": 32, "num_hidden_layers": 2, "q_n_hidden_layers": 2, "batch_size": 32, "eta": 1.0,
            "num_epochs": EPOCHS, "num_updates_on_epoch": UPDATES, "eval_every": 2, "eval_episodes": 1,
            "checkpoint_every": 1, "keep_checkpoints": 10, "threads": 2, "progress": "none", "train_seed": 3}


def cli_flags(config):
    flags = []
    for key, value in config.items():
        flags += [f"--{key}", str(value).lower() if isinstance(value, bool) else str(value)]
    return flags


def checkpoint_contents(path):
    meta, tensors = state_file.read(path)
    # Everything but the wall time, timing.jsonl's length, what names the run directory and the checksum over them.
    meta = {k: v for k, v in meta.items() if k not in ("run.wall_s", "run.timing_bytes", "config", "checksum")}
    return meta, {name: raw for name, (_, raw) in tensors.items()}


def assert_same_run(a, b, interrupted=False):
    """b's metrics files and checkpoints equal a's (an interrupted run has one more checkpoint, at the stop)."""
    for name in ("metrics.jsonl", "metrics.csv"):
        with open(os.path.join(a, name), "rb") as fa, open(os.path.join(b, name), "rb") as fb:
            assert fa.read() == fb.read(), name
    names = sorted(os.listdir(os.path.join(a, "checkpoints")))
    others = sorted(os.listdir(os.path.join(b, "checkpoints")))
    assert "best.safetensors" in names and len(names) == EPOCHS + 1
    # A stop between epochs checkpoints under an epoch's name; within one, under its own.
    assert set(names) <= set(others) and len(others) - len(names) in ((0, 1) if interrupted else (0,))
    for name in names:
        assert checkpoint_contents(os.path.join(a, "checkpoints", name)) == \
            checkpoint_contents(os.path.join(b, "checkpoints", name)), name


@pytest.fixture(scope="module")
def cli_run(work, config):
    run_dir = work / "cli_run"
    run_edac("train", *cli_flags(config), "--run_dir", run_dir, "--overwrite")
    return run_dir


def test_same_results_as_the_cli(work, config, cli_run):
    rows = []
    result = edac.train(config, run_dir=str(work / "py_run"), overwrite=True, callback=rows.append)
    assert result["status"] == "finished" and result["updates"] == EPOCHS * UPDATES and result["epochs"] == EPOCHS
    assert_same_run(cli_run, work / "py_run")
    with open(cli_run / "metrics.jsonl") as f:
        assert rows == [json.loads(line) for line in f]
    assert "normalized_score" in rows[1] and "normalized_score" not in rows[0]  # evaluated every 2 epochs
    with open(cli_run / "summary.json") as f:
        assert json.load(f)["last"]["normalized_score"] == result["last_normalized_score"]


def test_keyboard_interrupt_checkpoints_and_resumes_exactly(work, config, cli_run):
    run_dir = str(work / "interrupted")
    first_epoch = threading.Event()

    def ctrl_c_after_first_epoch():
        first_epoch.wait(60)
        os.kill(os.getpid(), signal.SIGINT)  # while the engine trains, the GIL released

    thread = threading.Thread(target=ctrl_c_after_first_epoch)
    thread.start()
    with pytest.raises(KeyboardInterrupt):
        edac.train(config, run_dir=run_dir, overwrite=True, callback=lambda row: first_epoch.set())
    thread.join()
    with open(os.path.join(run_dir, "summary.json")) as f:
        summary = json.load(f)
    assert summary["status"] == "interrupted" and summary["updates"] < EPOCHS * UPDATES
    result = edac.train(resume=run_dir)
    assert result["status"] == "finished"
    assert_same_run(cli_run, run_dir, interrupted=True)


def test_every_epoch_is_in_the_files_when_it_ends(work, config):
    """What edac sweep status, the dashboard and TensorBoard read: each epoch's rows are in the
    files as soon as the epoch ends, not only at the next checkpoint."""
    run_dir = work / "visible"
    seen = []

    def look(row):
        with open(run_dir / "metrics.jsonl") as f:
            rows = [json.loads(line) for line in f]
        with open(run_dir / "metrics.csv") as f:
            csv_rows = f.read().splitlines()[1:]
        with open(run_dir / "timing.jsonl") as f:
            timing = [json.loads(line) for line in f]
        seen.append((rows[-1] == row, len(rows), len(csv_rows), timing[-1]["epoch"], os.path.getsize(events)))

    events = run_dir / "events.out.tfevents.edac"
    edac.train(dict(config, checkpoint_every=100), run_dir=str(run_dir), overwrite=True, callback=look)
    assert [s[:4] for s in seen] == [(True, e, e, e) for e in range(1, EPOCHS + 1)]
    assert all(a[4] < b[4] for a, b in zip(seen, seen[1:]))  # the event file grows every epoch


def test_callback_false_stops_and_errors_propagate(work, config):
    result = edac.train(config, run_dir=str(work / "stopped"), overwrite=True, callback=lambda row: row["epoch"] < 2)
    assert result["status"] == "interrupted" and result["epochs"] == 2

    def broken(row):
        raise RuntimeError("callback failed")

    with pytest.raises(RuntimeError, match="callback failed"):
        edac.train(config, run_dir=str(work / "broken"), overwrite=True, callback=broken)
    with open(work / "broken" / "summary.json") as f:
        assert json.load(f)["status"] == "interrupted"


def test_config_errors_and_sources(work, config, tmp_path):
    with pytest.raises(ValueError, match="num_critics"):
        edac.train(config, num_critics=0, run_dir=str(tmp_path / "x"))
    with pytest.raises(ValueError, match="no_such_key"):
        edac.train(config, no_such_key=1, run_dir=str(tmp_path / "x"))
    with pytest.raises(FileNotFoundError, match="missing.yaml"):
        edac.train(str(tmp_path / "missing.yaml"))
    yaml_text = edac.train(preset="edac/hopper-medium", print_config=True, num_epochs=7)
    assert "num_epochs: 7" in yaml_text and "eta:" in yaml_text
    assert not (tmp_path / "x").exists()
    assert "edac/hopper-medium" in edac.preset_names()
    # NumPy scalars (a grid from np.arange) and paths are config values as their Python kin are.
    yaml_text = edac.train(preset="edac/hopper-medium", print_config=True, num_epochs=np.int64(7), eta=np.float32(2.5),
                           normalize=np.bool_(True), dataset=pathlib.Path("/data/hopper.hdf5"))
    assert all(line in yaml_text for line in ("num_epochs: 7", "eta: 2.5", "normalize: true", "/data/hopper.hdf5"))
    # A dataset or run directory that is not there is FileNotFoundError, before anything is written.
    with pytest.raises(FileNotFoundError, match="none.hdf5"):
        edac.train(config, dataset=str(tmp_path / "none.hdf5"), run_dir=str(tmp_path / "x"))
    with pytest.raises(FileNotFoundError, match="make it with"):
        edac.train(dict(config, dataset=""), data_dir=str(tmp_path), run_dir=str(tmp_path / "x"))
    with pytest.raises(FileNotFoundError, match="no_such_run"):
        edac.train(resume=tmp_path / "no_such_run")
    assert not (tmp_path / "x").exists()


def test_the_gil_is_released_while_training(work, config):
    """A Python thread keeps running while the engine trains: in most 20 ms windows of the run it
    ticks (holding the GIL, the engine would stop it for the whole run)."""
    ticks = []
    running = threading.Event()
    running.set()

    def count():
        n = 0
        while running.is_set():
            n += 1
            if n % 200 == 0:
                ticks.append(time.monotonic())

    thread = threading.Thread(target=count)
    thread.start()
    try:
        start = time.monotonic()
        edac.train({**config, "num_epochs": 2, "num_updates_on_epoch": 300}, run_dir=str(work / "gil"), overwrite=True)
        end = time.monotonic()
    finally:
        running.clear()
        thread.join()
    windows = int((end - start) / 0.02)
    ticked = {int((t - start) / 0.02) for t in ticks if start <= t < start + windows * 0.02}
    assert windows >= 5 and len(ticked) > 0.5 * windows, (len(ticked), windows)
