"""edac.compat.gym: the old gym API with D4RL's methods, as D4RL scripts call them."""
import numpy as np
import pytest

import edac
import edac.compat.d4rl as d4rl
import edac.compat.gym as gym


def test_old_api_and_time_limit():
    env = gym.make("halfcheetah-medium-v2")
    assert env._max_episode_steps == 1000 and env.observation_space.shape == (17,)
    assert env.seed(4) == [4]
    obs = env.reset()
    assert isinstance(obs, np.ndarray) and obs.shape == (17,)
    # seed(s) + reset() is the Gymnasium env's reset(seed=s).
    assert np.array_equal(obs, edac.make("halfcheetah").reset(seed=4)[0])
    for t in range(1, 1001):
        obs, reward, done, info = env.step(np.zeros(6))
        if done:
            break
    assert t == 1000 and info["TimeLimit.truncated"] is True and isinstance(reward, float)


def test_terminal_is_not_a_time_limit():
    env = gym.make("hopper-medium-v2")
    env.seed(0)
    env.reset()
    done = False
    while not done:
        _, _, done, info = env.step(np.array([1.0, -1.0, 1.0]))
    assert "TimeLimit.truncated" not in info


def test_normalized_scores_are_d4rl_fractions():
    env = gym.make("walker2d-medium-v2")
    assert env.get_normalized_score(env.ref_max_score) == pytest.approx(1.0)
    assert env.get_normalized_score(env.ref_min_score) == 0.0
    assert d4rl.get_normalized_score("walker2d-medium-v2", env.ref_max_score) == pytest.approx(1.0)
    assert 100 * env.get_normalized_score(1234.0) == pytest.approx(edac.normalized_score("walker2d", 1234.0))


def test_wrappers_as_corl_uses_them():
    env = gym.make("hopper-medium-v2")
    mean, std = np.full(11, 0.5), np.full(11, 2.0)
    wrapped = gym.wrappers.TransformReward(gym.wrappers.TransformObservation(env, lambda s: (s - mean) / std),
                                           lambda r: 10 * r)
    plain = gym.make("hopper-medium-v2")
    wrapped.seed(1)
    plain.seed(1)
    assert np.array_equal(wrapped.reset(), (plain.reset() - mean) / std)
    assert wrapped._max_episode_steps == 1000 and wrapped.unwrapped is env
    _, reward, _, _ = wrapped.step(np.zeros(3))
    _, raw, _, _ = plain.step(np.zeros(3))
    assert reward == 10 * raw
