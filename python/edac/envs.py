"""The environments with the Gymnasium API: edac.make(id) and edac.make_vec(id, n).

reset, step, get_state and set_state are the engine's own (edac._edac); this module adds what
Gymnasium code reads around them: the spaces, spec, metadata, unwrapped, close."""
from dataclasses import dataclass, field

import numpy as np

from . import _edac
from .spaces import Box


@dataclass
class EnvSpec:
    """What Gymnasium's EnvSpec says about an env (id, max_episode_steps, ...)."""

    id: str
    entry_point: str = "edac:make"
    reward_threshold: float = None
    nondeterministic: bool = False
    max_episode_steps: int = 1000
    order_enforce: bool = True
    disable_env_checker: bool = True
    kwargs: dict = field(default_factory=dict)


def _spaces(constants):
    observation_space = Box(-np.inf, np.inf, (constants["obs_dim"],), np.float64)
    action_space = Box(constants["action_low"], constants["action_high"], (constants["act_dim"],), np.float32)
    return observation_space, action_space


class Env(_edac._Env):
    """HalfCheetah, Hopper or Walker2d with gym v2's rules (D4RL's -v2 environments).

    reset(*, seed=None, options=None) -> (obs, info); step(action) -> (obs, reward, terminated,
    truncated, info). Observations are float64 arrays, actions float32 or float64 arrays of
    action_space.shape. truncated is the 1000-step time limit (or an unstable simulation,
    info["unstable"]); terminated is the env's own rule (the hopper fell)."""

    metadata = {"render_modes": []}
    render_mode = None

    def __init__(self, id):
        super().__init__(id)
        self.constants = self._spec  # every constant of the env: dimensions, timestep, reference scores
        self.spec = EnvSpec(id=id, max_episode_steps=self.constants["max_episode_steps"])
        self.observation_space, self.action_space = _spaces(self.constants)
        self.reward_range = (-np.inf, np.inf)

    @property
    def unwrapped(self):
        return self

    @property
    def np_random(self):
        return self.action_space.np_random

    def close(self):
        pass

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
        return False

    def __repr__(self):
        return f"<edac.Env {self.spec.id}>"


class VectorEnv(_edac._VectorEnv):
    """num_envs copies stepped together on worker threads with the GIL released.

    reset(*, seed=None) -> (obs (n, obs_dim), info); step(actions (n, act_dim)) -> (obs,
    rewards, terminated, truncated, info) as arrays of n. A copy whose episode ended resets
    itself in the same step: its row of obs is then the new episode's first observation, and
    info["final_observation"][i] (with info["_final_observation"][i] True) the last one."""

    metadata = {"render_modes": [], "autoreset_mode": "same-step"}
    render_mode = None

    def __init__(self, id, num_envs, threads=0):
        super().__init__(id, num_envs, threads)
        self.constants = self._spec
        self.spec = EnvSpec(id=id, max_episode_steps=self.constants["max_episode_steps"])
        self.single_observation_space, self.single_action_space = _spaces(self.constants)
        n = num_envs
        self.observation_space = Box(-np.inf, np.inf, (n, self.constants["obs_dim"]), np.float64)
        single = self.single_action_space
        self.action_space = Box(np.broadcast_to(single.low, (n,) + single.shape),
                                np.broadcast_to(single.high, (n,) + single.shape), (n,) + single.shape, np.float32)

    @property
    def unwrapped(self):
        return self

    def close(self):
        pass

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
        return False

    def __repr__(self):
        return f"<edac.VectorEnv {self.spec.id} x{self.num_envs}>"


def make(id, **kwargs):
    """An env by name (halfcheetah, hopper, walker2d) or D4RL id (hopper-medium-v2)."""
    if kwargs:
        raise TypeError(f"edac.make takes no options (got {sorted(kwargs)})")
    return Env(id)


def make_vec(id, num_envs=1, threads=0):
    """num_envs copies of an env on min(num_envs, cores) threads (or `threads`)."""
    return VectorEnv(id, num_envs, threads)
