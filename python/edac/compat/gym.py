"""The old gym API (gym < 0.26) with D4RL's OfflineEnv methods, for scripts written against
``import gym, d4rl``: ``env = gym.make("hopper-medium-v2")`` then ``env.seed(s)``,
``obs = env.reset()``, ``obs, reward, done, info = env.step(a)``, ``env._max_episode_steps``,
``env.get_normalized_score(ret)`` and ``env.get_dataset()``.

The dataset of a D4RL id is found as ``edac train`` finds it (~/.d4rl/datasets, then
~/.edac/datasets), with the same error naming the ``edac collect dataset`` command that makes it."""
import numpy as np

from .. import _edac
from ..envs import Env, _render_settings
from . import gym_wrappers as wrappers  # noqa: F401  (gym.wrappers.TransformObservation, ...)


class OfflineEnv:
    """An edac env with the old gym API and D4RL's dataset methods."""

    metadata = {"render.modes": ["rgb_array"]}

    def __init__(self, id, dataset_path=None, data_dir=None):
        self._env = Env(id)
        self._id = id
        self._dataset_path = dataset_path
        self._data_dir = data_dir or ""
        self._next_seed = None
        self.observation_space = self._env.observation_space
        self.action_space = self._env.action_space
        self.spec = self._env.spec
        self._max_episode_steps = self.spec.max_episode_steps
        self.ref_min_score = self._env.constants["ref_min_score"]
        self.ref_max_score = self._env.constants["ref_max_score"]
        self.reward_range = (-np.inf, np.inf)

    def seed(self, seed=None):
        """The next reset() starts from `seed`; later ones continue its episodes. Also seeds action_space."""
        self._next_seed = seed
        self.action_space.seed(seed)
        return [seed]

    def reset(self, **kwargs):
        obs, _ = self._env.reset(seed=self._next_seed if "seed" not in kwargs else kwargs.pop("seed"), **kwargs)
        self._next_seed = None
        return obs

    def step(self, action):
        """(obs, reward, done, info); info["TimeLimit.truncated"] when the time limit ended a
        live episode, as gym's TimeLimit wrapper (not when an unstable simulation ended it:
        info["unstable"] says that)."""
        obs, reward, terminated, truncated, info = self._env.step(action)
        done = terminated or truncated
        if truncated and not info.get("unstable", False):
            info["TimeLimit.truncated"] = not terminated
        return obs, reward, done, info

    def render(self, mode="human", width=500, height=500):
        """Old gym's MuJoCo render: mode="rgb_array" gives the current state as a (height, width,
        3) uint8 picture (500 x 500 by default, as gym's); there is no window for "human"."""
        if mode != "rgb_array":
            raise _edac.Error(f"render(mode={mode!r}): edac renders offscreen only; use mode='rgb_array'")
        _render_settings(mode, width, height)
        return self._env._render(width, height)

    def get_normalized_score(self, score):
        """D4RL's normalised score as D4RL returns it: a fraction, (score − random) / (expert − random)."""
        return (score - self.ref_min_score) / (self.ref_max_score - self.ref_min_score)

    def dataset_path(self):
        """The file get_dataset() reads."""
        return self._dataset_path or _edac.resolve_dataset(self._id, self._data_dir)

    def get_dataset(self, h5path=None):
        """D4RL's dict of numpy arrays for this env's dataset (or for the file `h5path`)."""
        return _edac.load_dataset(h5path or self.dataset_path())

    def get_state(self):
        return self._env.get_state()

    def set_state(self, qpos, qvel):
        self._env.set_state(qpos, qvel)

    @property
    def unwrapped(self):
        return self

    def close(self):
        pass

    def __repr__(self):
        return f"<edac.compat.gym.OfflineEnv {self._id}>"


def make(id, **kwargs):
    """An env by D4RL id (hopper-medium-v2) or name, with the old gym API. Options:
    dataset_path (the file get_dataset reads), data_dir (where to look for it)."""
    return OfflineEnv(id, **kwargs)
