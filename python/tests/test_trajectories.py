"""The Python env gives bit-identical trajectories to the C++ env (python/tests/env_trajectory.cpp
steps env::Environment directly) for the same seed and actions; make_vec's copies equal single envs."""
import subprocess

import numpy as np
import pytest

import edac
from conftest import ENV_TRAJECTORY


def python_trajectory(name, seed, actions):
    env = edac.make(name)
    obs, _ = env.reset(seed=seed)
    out = [obs]
    for action in actions:
        obs, reward, terminated, truncated, _ = env.step(action)
        out += [obs, [reward, float(terminated), float(truncated)]]
        if terminated or truncated:
            break
    return np.concatenate(out)


@pytest.mark.parametrize("name,act_dim", [("halfcheetah", 6), ("hopper", 3), ("walker2d", 6)])
def test_bit_identical_to_the_cpp_env(tmp_path, name, act_dim):
    seed = 1234567
    # Actions beyond [-1, 1] too: both sides clip them the same way.
    actions = np.random.default_rng(7).uniform(-1.3, 1.3, (300, act_dim))
    actions.tofile(tmp_path / "actions.f64")
    subprocess.run([ENV_TRAJECTORY, name, str(seed), tmp_path / "actions.f64", tmp_path / "cpp.f64"], check=True)
    cpp = np.fromfile(tmp_path / "cpp.f64", dtype=np.float64)
    py = python_trajectory(name, seed, actions)
    assert cpp.shape == py.shape
    assert np.array_equal(cpp, py)  # bit for bit (np.array_equal compares exactly)


def test_float32_actions_widen_exactly():
    actions = np.random.default_rng(1).uniform(-1, 1, (40, 3)).astype(np.float32)
    assert np.array_equal(python_trajectory("hopper", 5, actions), python_trajectory("hopper", 5, actions.astype(np.float64)))


def test_make_vec_copies_equal_single_envs():
    n, steps = 3, 1200  # past the first time limits: autoreset included
    vec = edac.make_vec("hopper", n)
    assert vec.num_envs == n and vec.single_action_space.shape == (3,) and vec.action_space.shape == (n, 3)
    obs, _ = vec.reset(seed=10)
    singles = [edac.make("hopper") for _ in range(n)]
    single_obs = [env.reset(seed=10 + i)[0] for i, env in enumerate(singles)]
    assert np.array_equal(obs, np.stack(single_obs))
    rng = np.random.default_rng(0)
    ends = 0
    for _ in range(steps):
        actions = rng.uniform(-1, 1, (n, 3))
        obs, rewards, terminated, truncated, info = vec.step(actions)
        assert obs.shape == (n, 11) and rewards.shape == (n,) and terminated.dtype == np.bool_
        for i, env in enumerate(singles):
            o, r, term, trunc, single_info = env.step(actions[i])
            assert r == rewards[i] and term == terminated[i] and trunc == truncated[i]
            if term or trunc:
                ends += 1
                assert info["_final_observation"][i] and np.array_equal(info["final_observation"][i], o)
                assert info["_final_info"][i] and info["final_info"][i] == single_info
                o, _ = env.reset()  # the next episode of the same seed, as the vector env's copy
            else:
                assert info["final_info"][i] is None and not info["_final_info"][i]
            assert np.array_equal(obs[i], o)
    assert ends > n


def test_make_vec_next_step_autoreset_is_gymnasium_1s():
    """autoreset_mode="next-step": the step that ends an episode returns its last observation;
    the copy's next step ignores its action and resets it (reward 0, not terminated or
    truncated, the reset's episode_seed in place of a step's info), as Gymnasium 1.x's vector envs."""
    n = 3
    vec = edac.make_vec("hopper", n, autoreset_mode="next-step")
    assert vec.metadata["autoreset_mode"] == "next-step"
    obs, _ = vec.reset(seed=10)
    singles = [edac.make("hopper") for _ in range(n)]
    assert np.array_equal(obs, np.stack([env.reset(seed=10 + i)[0] for i, env in enumerate(singles)]))
    rng = np.random.default_rng(0)
    pending = [False] * n  # copy i's episode ended at the last step
    ends = resets = 0
    for _ in range(300):
        actions = rng.uniform(-1, 1, (n, 3))
        obs, rewards, terminated, truncated, info = vec.step(actions)
        assert "final_observation" not in info and "final_info" not in info
        for i, env in enumerate(singles):
            if pending[i]:
                o, single_info = env.reset()
                assert rewards[i] == 0 and not terminated[i] and not truncated[i]
                assert info["_episode_seed"][i] and info["episode_seed"][i] == single_info["episode_seed"]
                assert "_reward_forward" not in info or not info["_reward_forward"][i]
                pending[i] = False
                resets += 1
            else:
                o, r, term, trunc, single_info = env.step(actions[i])
                assert r == rewards[i] and term == terminated[i] and trunc == truncated[i]
                assert info["_reward_forward"][i] and info["reward_forward"][i] == single_info["reward_forward"]
                assert info["x_position"][i] == single_info["x_position"]
                assert info["elapsed_steps"][i] == single_info["elapsed_steps"]
                assert "_episode_seed" not in info or not info["_episode_seed"][i]
                pending[i] = bool(term or trunc)
                ends += pending[i]
            assert np.array_equal(obs[i], o)
    assert ends >= n and resets >= n - 1
    # reset() ends every episode there and then: no copy resets again at the next step.
    while not any(pending):
        obs, _, terminated, truncated, _ = vec.step(rng.uniform(-1, 1, (n, 3)))
        pending = list(terminated | truncated)
    vec.reset(seed=3)
    _, rewards, _, _, info = vec.step(np.zeros((n, 3)))
    assert info["_reward_forward"].all() and "episode_seed" not in info and (rewards != 0).all()
    with pytest.raises(edac.Error, match="autoreset_mode 'next_step' is not one of 'same-step'"):
        edac.make_vec("hopper", 2, autoreset_mode="next_step")


def test_make_vec_unseeded_copies_differ():
    obs, _ = edac.make_vec("walker2d", 2).reset()
    assert not np.array_equal(obs[0], obs[1])
