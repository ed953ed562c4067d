"""D4RL's functions for scripts written against ``import d4rl``: qlearning_dataset and
get_normalized_score, on edac's reader (D4RL HDF5 and Minari) and transition code."""
import os

import numpy as np

from .. import _edac
from ..envs import Env


def _dataset_path(env_or_path):
    if isinstance(env_or_path, (str, os.PathLike)):
        path = os.fspath(env_or_path)
        # A file or Minari folder as it is (the reader names one that is missing); otherwise a
        # D4RL id, found as `edac train` finds it.
        if os.path.exists(path) or os.sep in path or path.endswith((".hdf5", ".h5")):
            return path
        return _edac.resolve_dataset(path)
    if hasattr(env_or_path, "dataset_path"):
        return env_or_path.dataset_path()
    if isinstance(env_or_path, Env):
        return _edac.resolve_dataset(env_or_path.spec.id)
    raise TypeError("qlearning_dataset: expected an env from edac.compat.gym.make or edac.make, a D4RL id or a "
                    f"dataset path, not {type(env_or_path).__name__}")


def _max_episode_steps(env_or_path):
    steps = getattr(env_or_path, "_max_episode_steps", None)
    if steps is None and isinstance(env_or_path, Env):
        steps = env_or_path.spec.max_episode_steps
    return steps or 1000


def qlearning_dataset(env, dataset=None, terminate_on_end=False, **kwargs):
    """D4RL's qlearning_dataset: for each row i but the last, (observations[i], actions[i],
    observations[i + 1], rewards[i], terminals[i]), skipping the last row of each timed-out
    episode (timeouts, or without them the step counter reaching max_episode_steps − 1) unless
    terminate_on_end. `env`: an env (its dataset), a D4RL id or a dataset path; `dataset`, when
    given, a dict as get_dataset returns it. float32 arrays, terminals as bools."""
    if kwargs:
        raise TypeError(f"qlearning_dataset: unknown options {sorted(kwargs)}")
    if dataset is not None:
        return _edac._qlearning_arrays(dataset, terminate_on_end, _max_episode_steps(env))
    return _edac._qlearning_dataset(_dataset_path(env), terminate_on_end, _max_episode_steps(env))


def get_normalized_score(env_name, score):
    """D4RL's d4rl.get_normalized_score: a fraction, (score − random) / (expert − random)."""
    spec = _edac.env_spec(env_name)
    fraction = (np.asarray(score, dtype=np.float64) - spec["ref_min_score"]) / (spec["ref_max_score"] - spec["ref_min_score"])
    return float(fraction) if fraction.ndim == 0 else fraction
