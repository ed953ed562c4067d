"""edac from Python: D4RL's v2 environments (Gymnasium API), D4RL and Minari datasets, trained
policies and training, on edac's engine, without gym, mujoco-py or d4rl (docs/python.md).

    import edac
    env = edac.make("hopper-medium-v2")
    obs, info = env.reset(seed=0)
    obs, reward, terminated, truncated, info = env.step(env.action_space.sample())

edac.compat.gym and edac.compat.d4rl give the old gym / D4RL API for existing scripts."""
from ._edac import (
    Error,
    Policy,
    __version__,
    env_names,
    env_spec,
    load_dataset,
    normalized_score,
    preset_names,
    resolve_dataset,
    resolve_env_name,
    validate_dataset,
)
from .envs import Env, EnvSpec, VectorEnv, make, make_vec
from .spaces import Box
from .training import train

__all__ = [
    "Box", "Env", "EnvSpec", "Error", "Policy", "VectorEnv", "__version__", "compat", "env_names", "env_spec",
    "load_dataset", "make", "make_vec", "normalized_score", "preset_names", "resolve_dataset", "resolve_env_name",
    "train", "validate_dataset",
]
from . import compat  # noqa: E402  (edac.compat.gym, edac.compat.d4rl, edac.compat.corl)
