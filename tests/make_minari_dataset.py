#!/usr/bin/python3
"""Writes a small Minari dataset directory with h5py, in Minari's HDF5 layout: <dir>/data/
main_data.hdf5 with episode_<id> groups (observations T + 1 rows) and metadata.json. Three hopper
episodes of 4, 6 and 3 steps; the second ends in a termination, the others are truncated.
With `bad` as the second argument, episode 1's observations have T rows instead of T + 1."""
import json
import os
import sys

import h5py
import numpy as np

root, bad = sys.argv[1], len(sys.argv) > 2
os.makedirs(os.path.join(root, "data"), exist_ok=True)
rng = np.random.default_rng(1)
with h5py.File(os.path.join(root, "data", "main_data.hdf5"), "w") as f:
    for i, (steps, terminated) in enumerate([(4, False), (6, True), (3, False)]):
        g = f.create_group(f"episode_{i}")
        g.attrs["id"] = i
        g.attrs["total_steps"] = steps
        rows = steps if (bad and i == 1) else steps + 1
        g["observations"] = rng.uniform(-1, 1, (rows, 11))
        g["actions"] = rng.uniform(-1, 1, (steps, 3)).astype(np.float32)
        g["rewards"] = np.full(steps, 1.0 + i)
        term = np.zeros(steps, dtype=bool)
        trunc = np.zeros(steps, dtype=bool)
        (term if terminated else trunc)[-1] = True
        g["terminations"] = term
        g["truncations"] = trunc
with open(os.path.join(root, "data", "metadata.json"), "w") as m:
    json.dump({"dataset_id": "mujoco/hopper/medium-v0", "total_episodes": 3, "total_steps": 13,
               "algorithm_name": "SAC", "minari_version": "0.4.3"}, m)
