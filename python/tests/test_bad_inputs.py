"""Bad inputs from Python are exceptions with clear messages, never a crash or a silent cast:
wrong action length, NaN, float16, integer and non-contiguous arrays, unknown env ids, bad seeds,
missing datasets, wrong observation shapes."""
import os
import pathlib

import numpy as np
import pytest

import edac
import edac.compat.gym as gym
from conftest import SOURCE_DIR


@pytest.fixture
def env():
    e = edac.make("hopper")
    e.reset(seed=0)
    return e


def test_wrong_action_length(env):
    with pytest.raises(ValueError, match=r"action has shape \(4,\); expected \(3,\)"):
        env.step(np.zeros(4))
    with pytest.raises(ValueError, match=r"expected \(3,\)"):
        env.step(np.zeros((1, 3)))


def test_nan_action(env):
    with pytest.raises(ValueError, match=r"hopper: action\[1\] \(leg\) is not finite"):
        env.step(np.array([0.0, np.nan, 0.0]))
    with pytest.raises(ValueError, match="not finite"):
        env.step([0.0, 0.0, np.inf])
    env.step(np.zeros(3))  # the env is still usable: the refused action did not step it


def test_float16_and_integer_arrays(env):
    with pytest.raises(TypeError, match=r"dtype float16; expected a float32 or float64 array of shape \(3,\)"):
        env.step(np.zeros(3, dtype=np.float16))
    with pytest.raises(TypeError, match="dtype int64"):
        env.step(np.zeros(3, dtype=np.int64))
    with pytest.raises(TypeError, match="dtype >f8"):
        env.step(np.zeros(3, dtype=">f8"))
    with pytest.raises(TypeError, match="not str"):
        env.step("0 0 0")


def test_non_contiguous_arrays(env):
    strided = np.zeros(6)[::2]
    with pytest.raises(ValueError, match="not C-contiguous"):
        env.step(strided)
    env.step(np.ascontiguousarray(strided))
    vec = edac.make_vec("hopper", 2)
    vec.reset(seed=0)
    with pytest.raises(ValueError, match=r"actions is not C-contiguous"):
        vec.step(np.zeros((3, 2)).T)
    with pytest.raises(ValueError, match=r"actions\[1, 2\] is not finite"):
        vec.step(np.array([[0, 0, 0], [0, 0, np.nan]], dtype=np.float64))


def test_unknown_env_id():
    with pytest.raises(ValueError, match="hoper.*halfcheetah, hopper, walker2d"):
        edac.make("hoper-medium-v2")
    with pytest.raises(ValueError, match="hoper"):
        gym.make("hoper-medium-v2")
    with pytest.raises(ValueError):
        edac.make_vec("cartpole", 2)
    with pytest.raises(ValueError, match="at least 1"):
        edac.make_vec("hopper", 0)
    # An env's name with a dataset kind that D4RL does not have is not taken for the env.
    for bad in ("hopper-banana-v2", "hopper-medium-v", "hopper-medium-vx"):
        with pytest.raises(ValueError, match=f"'{bad}' is neither an env name.*random, medium"):
            edac.make(bad)
    with pytest.raises(ValueError, match="banana"):
        edac.make_vec("walker2d-banana-v2", 2)
    for good in ("hopper", "hopper-v2", "hopper-medium-replay-v2", "hopper-full-replay-v0"):
        assert edac.make(good).constants["obs_dim"] == 11


def test_bad_seeds_and_options(env):
    with pytest.raises(ValueError, match=r"outside \[0, 2\*\*64\)"):
        env.reset(seed=-1)
    with pytest.raises(TypeError, match="seed must be an int"):
        env.reset(seed=1.5)
    with pytest.raises(ValueError, match="no options"):
        env.reset(options={"init": 1})
    with pytest.raises(ValueError, match=r"qpos has shape \(5,\); expected \(6,\)"):
        env.set_state(np.zeros(5), np.zeros(6))
    with pytest.raises(ValueError, match=r"qvel\[2\] is not finite"):
        env.set_state(np.zeros(6), np.array([0, 0, np.nan, 0, 0, 0.0]))


def test_missing_dataset(tmp_path):
    with pytest.raises(FileNotFoundError, match="make it with: edac collect dataset halfcheetah medium"):
        gym.make("halfcheetah-medium-v2", data_dir=str(tmp_path)).get_dataset()
    with pytest.raises(FileNotFoundError):
        edac.validate_dataset(str(tmp_path / "none.hdf5"))


def test_paths_may_be_pathlib_paths(tmp_path):
    """Every function that takes a file takes an os.PathLike (pathlib.Path) as open() does."""
    with pytest.raises(FileNotFoundError):
        edac.load_dataset(tmp_path / "none.hdf5")
    with pytest.raises(FileNotFoundError):
        edac.validate_dataset(tmp_path / "none.hdf5")
    with pytest.raises(FileNotFoundError, match="make it with"):
        edac.resolve_dataset("hopper-medium-v2", data_dir=tmp_path)
    policy = edac.Policy.load(pathlib.Path(SOURCE_DIR) / "policies" / "hopper" / "expert.safetensors")
    policy.save(tmp_path / "copy.safetensors")
    assert edac.Policy.load(tmp_path / "copy.safetensors").obs_dim == 11
    with pytest.raises(TypeError):
        edac.load_dataset(3)


def test_not_a_dataset(tmp_path):
    path = tmp_path / "text.hdf5"
    path.write_text("not hdf5")
    with pytest.raises(edac.Error, match="text.hdf5"):
        edac.load_dataset(str(path))


def test_policy_observation_shapes():
    policy = edac.Policy.load(os.path.join(SOURCE_DIR, "policies", "hopper", "expert.safetensors"))
    with pytest.raises(ValueError, match=r"observation has shape \(17,\); expected \(11,\) or \(N, 11\)"):
        policy.act(np.zeros(17))
    with pytest.raises(ValueError, match=r"observation\[0, 4\] is not finite"):
        policy.act(np.array([[0, 0, 0, 0, np.nan, 0, 0, 0, 0, 0, 0]], dtype=np.float64))
    with pytest.raises(TypeError, match="float16"):
        policy.act(np.zeros(11, np.float16))
    with pytest.raises(ValueError, match="outside float32's range"):
        policy.act(np.full(11, 1e300))
