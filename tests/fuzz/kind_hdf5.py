"""Datasets: D4RL files (edac's and h5py's) and a Minari dataset, mutated byte by byte and
structure by structure (h5py), then read by `edac dataset validate`, `dataset info` and, for
one case in four, a one-update `edac train`."""
import os
import shutil
import subprocess

import h5py
import numpy as np

import harness
import mutate

D4RL_KEYS = ["observations", "actions", "rewards", "terminals", "timeouts", "next_observations", "infos/qpos",
             "infos/qvel", "infos/action_log_probs"]


def _replace(f, key, data):
    if key in f:
        del f[key]
    f[key] = data


def structural(rng, path):
    """One structural change of the HDF5 file at `path`, in place; returns what it did."""
    with h5py.File(path, "r+") as f:
        keys = [k for k in D4RL_KEYS if k in f] or list(f.keys())
        key = rng.choice(keys) if keys else "observations"
        rows = f[key].shape[0] if key in f and isinstance(f[key], h5py.Dataset) and f[key].shape else 10
        choice = rng.randrange(16)
        if choice == 0:
            del f[key]
            return "deleted " + key
        if choice == 1:
            dtype = rng.choice([np.int8, np.float16, np.uint64, np.complex64, "S4", np.bool_])
            _replace(f, key, np.zeros(f[key].shape if key in f else (rows,), dtype=dtype))
            return "%s as %s" % (key, dtype)
        if choice == 2:
            shape = rng.choice([(max(rows - 1, 0),), (rows + 1,), (0,), (rows, 2, 2), (rows, 1000), ()])
            _replace(f, key, np.zeros(shape, dtype=np.float32))
            return "%s reshaped to %s" % (key, shape)
        if choice == 3:
            data = np.array(f[key]).astype(np.float64) if key in f else np.zeros(rows)
            if data.size:
                data.flat[rng.randrange(data.size)] = rng.choice([np.nan, np.inf, -np.inf, 1e300, 3.5e38, -1e39, 2.0])
            _replace(f, key, data)
            return "a bad value in " + key
        if choice == 4:
            group = f.require_group("infos")
            group["self"] = group
            return "hard-link cycle infos/self"
        if choice == 5:
            f["loop"] = f["/"]
            return "hard link from the root to itself"
        if choice == 6:
            f["infos/soft"] = h5py.SoftLink("/infos/soft")
            f["dangling"] = h5py.SoftLink("/nowhere")
            return "self-referencing and dangling soft links"
        if choice == 7:
            f["infos/outside"] = h5py.ExternalLink("/etc/hostname", "/x")
            return "an external link"
        if choice == 8:
            if key in f:
                del f[key]
            width = 17
            f.create_dataset(key, shape=(10 ** rng.randint(6, 11), width), dtype=np.float32, chunks=(1024, width))
            return "%s declares a huge unwritten shape" % key
        if choice == 9:
            if key in f:
                del f[key]
            f.create_group(key)
            return key + " as a group"
        if choice == 10:
            g = f.require_group("metadata")
            g["bad"] = np.bytes_(b"\xff\xfe\x00x")
            g.attrs["\xe9"] = b"\xff"
            return "metadata with bytes that are not UTF-8"
        if choice == 11:
            g = f.require_group("infos")
            for i in range(rng.randint(50, 300)):
                g = g.create_group("g")
            return "deeply nested groups"
        if choice == 12:
            data = np.array(f["terminals"]).astype(np.int64) if "terminals" in f else np.zeros(rows, dtype=np.int64)
            if data.size:
                data[rng.randrange(data.size)] = rng.choice([2, -1, 255])
            _replace(f, "terminals", data)
            return "terminals with a value other than 0 or 1"
        if choice == 13:
            f.attrs["x" * rng.randint(1, 3000)] = np.zeros(rng.randint(1, 10000))
            return "large attributes"
        if choice == 14:
            for k in list(f.keys()):
                if k.startswith("episode_"):
                    g = f[k]
                    victim = rng.choice(list(g.keys())) if len(g) else None
                    if victim:
                        _replace(g, victim, np.zeros((rng.choice([0, 1, 3, 1000]), 11)))
                    return "minari episode %s/%s reshaped" % (k, victim)
            del f[key]
            f[key] = h5py.SoftLink("/" + rng.choice(keys))
            return key + " as a soft link to another key"
        name = rng.choice(["observations", "actions"])
        if name in f:
            data = np.array(f[name])
            _replace(f, name, data[:, : max(data.shape[1] - 1, 1)] if data.ndim == 2 else data)
        return "fewer columns in " + name


class Hdf5Kind:
    name = "hdf5"
    suffix = ".hdf5"

    def __init__(self, edac, repo, work, timeout):
        self.edac, self.repo, self.work, self.timeout = edac, repo, work, timeout
        self.seeds = []

    def prepare(self):
        edac_file = os.path.join(self.work, "edac_random.hdf5")
        subprocess.run([self.edac, "collect", "dataset", "halfcheetah", "random", "--size", "300", "--out", edac_file],
                       check=True, stdout=subprocess.DEVNULL)
        h5py_file = os.path.join(self.work, "h5py_hopper.hdf5")
        subprocess.run(["/usr/bin/python3", os.path.join(self.repo, "tests", "make_d4rl_file.py"), h5py_file], check=True)
        minari = os.path.join(self.work, "minari")
        subprocess.run(["/usr/bin/python3", os.path.join(self.repo, "tests", "make_minari_dataset.py"), minari], check=True)
        self.seeds = [(edac_file, "halfcheetah"), (h5py_file, "hopper"),
                      (os.path.join(minari, "data", "main_data.hdf5"), "hopper")]

    def make_case(self, rng, case_dir):
        """Writes a mutated dataset into `case_dir`; returns (path, description, env)."""
        seed, env = rng.choice(self.seeds)
        path = os.path.join(case_dir, os.path.basename(seed))
        if seed.endswith("main_data.hdf5"):
            # A Minari dataset is its directory: the file and its metadata.json.
            shutil.copy(os.path.join(os.path.dirname(seed), "metadata.json"), os.path.join(case_dir, "metadata.json"))
        shutil.copy(seed, path)
        if rng.random() < 0.5:
            with open(path, "rb") as f:
                data = f.read()
            with open(path, "wb") as f:
                f.write(mutate.mutate_bytes(rng, data))
            return path, "bytes of " + os.path.basename(seed), env
        try:
            what = structural(rng, path)
        except Exception as e:  # h5py refused this change: a byte mutation instead
            with open(path, "rb") as f:
                data = f.read()
            with open(path, "wb") as f:
                f.write(mutate.flip_bytes(rng, data))
            what = "bytes (h5py: %s)" % type(e).__name__
        if rng.random() < 0.3:
            with open(path, "rb") as f:
                data = f.read()
            with open(path, "wb") as f:
                f.write(mutate.flip_bytes(rng, data, 2))
            what += ", then bytes"
        return path, what + " of " + os.path.basename(seed), env

    def commands(self, path, env, train):
        out = [[self.edac, "dataset", "validate", path, "--env", env], [self.edac, "dataset", "info", path, "--json"]]
        if train:
            out.append([self.edac, "train", "--dataset", path, "--env_name", env + "-medium-v2", "--num_epochs", "1",
                        "--num_updates_on_epoch", "2", "--eval_episodes", "0", "--hidden_dim", "8", "--num_critics", "2",
                        "--batch_size", "4", "--threads", "1", "--progress", "none", "--overwrite",
                        "--run_dir", os.path.join(os.path.dirname(path), "run")])
        return out

    def run_file(self, path, env="hopper", train=True):
        """The worst outcome of the commands on one file: (outcome, detail)."""
        worst = (harness.Outcome.ACCEPTED, "")
        for command in self.commands(path, env, train):
            outcome, rc, output = harness.run(command, self.timeout)
            if outcome in (harness.Outcome.CRASH, harness.Outcome.HANG):
                return outcome, " ".join(command[1:3]) + ": " + harness.report_tail(outcome, output)
            if outcome == harness.Outcome.CLEAN and worst[0] == harness.Outcome.ACCEPTED:
                worst = (outcome, output.strip().splitlines()[-1] if output.strip() else "")
        return worst

    def run_case(self, rng, case_dir):
        path, what, env = self.make_case(rng, case_dir)
        outcome, detail = self.run_file(path, env, train=rng.random() < 0.25)
        return outcome, what, detail, [path]
