#!/usr/bin/python3
"""Writes a small D4RL-style file with h5py, as D4RL's collection scripts do (gzip, bools,
float32, byte-string and int32 metadata, a behaviour-policy layer), for the command-line and
Python tests. Rows: 3 episodes of hopper shape: a terminal at row 9, a timeout at row 19, then
5 rows of a partial episode."""
import sys

import h5py
import numpy as np

path = sys.argv[1]
n = 25
rng = np.random.default_rng(0)
terminals = np.zeros(n, dtype=bool)
timeouts = np.zeros(n, dtype=bool)
terminals[9] = True
timeouts[19] = True
with h5py.File(path, "w") as f:
    f.create_dataset("observations", data=rng.uniform(-1, 1, (n, 11)).astype(np.float32), compression="gzip")
    f.create_dataset("next_observations", data=rng.uniform(-1, 1, (n, 11)).astype(np.float32), compression="gzip")
    f.create_dataset("actions", data=rng.uniform(-1, 1, (n, 3)).astype(np.float32), compression="gzip")
    f.create_dataset("rewards", data=np.full(n, 2.0, dtype=np.float32), compression="gzip")
    f.create_dataset("terminals", data=terminals, compression="gzip")
    f.create_dataset("timeouts", data=timeouts, compression="gzip")
    f.create_dataset("infos/qpos", data=np.zeros((n, 6)), compression="gzip")
    f.create_dataset("infos/qvel", data=np.zeros((n, 6)), compression="gzip")
    f.create_dataset("infos/action_log_probs", data=np.zeros(n, dtype=np.float32), compression="gzip")
    f["metadata/algorithm"] = np.bytes_("SAC")
    f["metadata/iteration"] = np.int32(7)
    # A behaviour policy's layer, as D4RL's medium and expert files hold one (PyTorch (out, in)).
    f.create_dataset("metadata/policy/fc0/weight", data=np.arange(22, dtype=np.float32).reshape(2, 11) / 8,
                     compression="gzip")
    f["metadata/policy/nonlinearity"] = np.bytes_("relu")
