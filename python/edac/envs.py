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


def _render_settings(render_mode, width, height):
    """render_mode, width, height as make() takes them, checked before any env work depends on them."""
    if render_mode not in (None, "rgb_array"):
        raise _edac.Error(f"render_mode {render_mode!r} is not one of edac's: None or 'rgb_array' "
                          "(edac renders offscreen; there is no window for 'human')")
    for name, value in (("width", width), ("height", height)):
        if not isinstance(value, (int, np.integer)) or isinstance(value, bool):
            raise TypeError(f"{name} must be an int, not {type(value).__name__}")
        if not 1 <= value <= 8192:
            raise _edac.Error(f"{name} {value} is outside 1..8192 pixels")
    return render_mode, int(width), int(height)


class _EnvBasics:
    """What Gymnasium code calls on any env and edac's need not act on: unwrapped (no wrappers
    here), close (the engine frees its state with the object) and the context manager."""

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


class Env(_EnvBasics, _edac._Env):
    """HalfCheetah, Hopper or Walker2d with gym v2's rules (D4RL's -v2 environments).

    reset(*, seed=None, options=None) -> (obs, info); step(action) -> (obs, reward, terminated,
    truncated, info). Observations are float64 arrays, actions float32 or float64 arrays of
    action_space.shape. truncated is the 1000-step time limit (or an unstable simulation,
    info["unstable"]); terminated is the env's own rule (the hopper fell)."""

    metadata = {"render_modes": ["rgb_array"]}

    def __init__(self, id, render_mode=None, width=480, height=480):
        super().__init__(id)
        self.constants = self._spec  # every constant of the env: dimensions, timestep, reference scores
        self.spec = EnvSpec(id=id, max_episode_steps=self.constants["max_episode_steps"],
                            kwargs={"render_mode": render_mode, "width": width, "height": height})
        self.observation_space, self.action_space = _spaces(self.constants)
        self.reward_range = (-np.inf, np.inf)
        self.render_mode, self.width, self.height = _render_settings(render_mode, width, height)
        # An instance attribute: render_fps is the env's own (1 / dt), as Gymnasium's MuJoCo envs set it.
        self.metadata = {"render_modes": ["rgb_array"], "render_fps": round(1 / self.constants["dt"])}
        self._np_random = None

    def render(self):
        """The current state as an (height, width, 3) uint8 RGB array, seen from the side by the
        camera that follows the robot (the picture `edac render` draws, without its text).
        Needs render_mode="rgb_array" (Gymnasium's rule: the mode is chosen at make)."""
        if self.render_mode is None:
            raise _edac.Error(f"render() needs an env made with render_mode='rgb_array': "
                              f"edac.make({self.spec.id!r}, render_mode='rgb_array')")
        return self._render(self.width, self.height)

    def reset(self, *, seed=None, options=None):
        """(obs, info). seed=S starts the episodes of seed S, and reseeds np_random with S, as
        Gymnasium's reset does; without one the episodes go on from the last seed."""
        result = super().reset(seed=seed, options=options)
        if seed is not None:
            self._np_random = np.random.default_rng(seed)
        return result

    @property
    def np_random(self):
        """A NumPy Generator for code around the env (Gymnasium's env.np_random): reseeded by
        reset(seed=S) (np.random.default_rng(S), what Gymnasium's seeding gives), as seed 0
        before any seed, like the env's own episodes. The env's dynamics do not draw from it."""
        if self._np_random is None:
            self._np_random = np.random.default_rng(0)
        return self._np_random

    @np_random.setter
    def np_random(self, generator):
        if not isinstance(generator, np.random.Generator):
            raise TypeError(f"np_random must be a numpy.random.Generator, not {type(generator).__name__}")
        self._np_random = generator

    def __repr__(self):
        return f"<edac.Env {self.spec.id}>"


def _autoreset_mode(mode):
    """The engine's name of an autoreset mode ("same-step", "next-step"; Gymnasium's
    AutoresetMode, or its value "SameStep" / "NextStep", also taken) and what
    metadata["autoreset_mode"] holds: Gymnasium's AutoresetMode where Gymnasium 1.1 or later is
    installed, which its vector wrappers require, else the name."""
    value = getattr(mode, "value", mode)
    if not isinstance(value, str):
        raise TypeError(f"autoreset_mode must be 'same-step' or 'next-step', not {type(mode).__name__}")
    name = {"SameStep": "same-step", "NextStep": "next-step"}.get(value, value)
    try:
        from gymnasium.vector import AutoresetMode
    except (ImportError, AttributeError):
        return name, name
    tags = {"same-step": AutoresetMode.SAME_STEP, "next-step": AutoresetMode.NEXT_STEP}
    return name, tags.get(name, name)


class VectorEnv(_EnvBasics, _edac._VectorEnv):
    """num_envs copies stepped together on worker threads with the GIL released.

    reset(*, seed=None, options=None) -> (obs (n, obs_dim), info), seed an int S (copy i gets
    S + i) or a list of n seeds; step(actions (n, act_dim)) -> (obs, rewards, terminated,
    truncated, info) as new arrays of n, info in Gymnasium's vector layout (key: n values,
    "_key": which copies have one). A copy whose episode ended resets itself, as
    autoreset_mode says: "same-step" (Gymnasium 0.29) in the same step, its row of obs then the
    new episode's first observation and info["final_observation"][i] (with
    info["_final_observation"][i] True) the last one; "next-step" (Gymnasium 1.x) at its next
    step, which ignores its action and returns the new episode's first observation with reward
    0, neither terminated nor truncated, and info["episode_seed"][i] in place of a step's info."""

    metadata = {"render_modes": ["rgb_array"], "autoreset_mode": "same-step"}

    def __init__(self, id, num_envs, threads=0, render_mode=None, width=480, height=480, autoreset_mode="same-step"):
        self.render_mode, self.width, self.height = _render_settings(render_mode, width, height)
        mode, mode_tag = _autoreset_mode(autoreset_mode)
        super().__init__(id, num_envs, threads, mode)
        self.constants = self._spec
        self.spec = EnvSpec(id=id, max_episode_steps=self.constants["max_episode_steps"])
        self.single_observation_space, self.single_action_space = _spaces(self.constants)
        n = num_envs
        self.observation_space = Box(-np.inf, np.inf, (n, self.constants["obs_dim"]), np.float64)
        single = self.single_action_space
        self.action_space = Box(np.broadcast_to(single.low, (n,) + single.shape),
                                np.broadcast_to(single.high, (n,) + single.shape), (n,) + single.shape, np.float32)
        self.metadata = {"render_modes": ["rgb_array"], "autoreset_mode": mode_tag,
                         "render_fps": round(1 / self.constants["dt"])}

    def render(self):
        """A tuple of num_envs (height, width, 3) uint8 pictures, one per copy, drawn in parallel
        (Gymnasium's vector render). Needs render_mode="rgb_array"."""
        if self.render_mode is None:
            raise _edac.Error(f"render() needs a vector env made with render_mode='rgb_array': "
                              f"edac.make_vec({self.spec.id!r}, {self.num_envs}, render_mode='rgb_array')")
        return self._render(self.width, self.height)

    def __repr__(self):
        return f"<edac.VectorEnv {self.spec.id} x{self.num_envs}>"


def make(id, render_mode=None, width=480, height=480, **kwargs):
    """An env by name (halfcheetah, hopper, walker2d) or D4RL id (hopper-medium-v2);
    render_mode="rgb_array" makes render() return width × height pictures."""
    if kwargs:
        raise TypeError(f"edac.make takes no options but render_mode, width and height (got {sorted(kwargs)})")
    return Env(id, render_mode=render_mode, width=width, height=height)


def make_vec(id, num_envs=1, threads=0, render_mode=None, width=480, height=480, autoreset_mode="same-step"):
    """num_envs copies of an env on min(num_envs, cores) threads (or `threads`);
    render_mode="rgb_array" makes render() return one width × height picture per copy;
    autoreset_mode "same-step" (Gymnasium 0.29's vector envs) or "next-step" (Gymnasium 1.x's)."""
    return VectorEnv(id, num_envs, threads, render_mode=render_mode, width=width, height=height,
                     autoreset_mode=autoreset_mode)
