"""The Gymnasium API contract (written from Gymnasium's documentation, without importing it):
reset/step types and shapes, seeding, terminated vs truncated, spaces, spec, state."""
import numpy as np
import pytest

import edac


@pytest.mark.parametrize("name,obs_dim,act_dim", [("halfcheetah", 17, 6), ("hopper", 11, 3), ("walker2d", 17, 6)])
def test_reset_and_step_types_and_shapes(name, obs_dim, act_dim):
    env = edac.make(name)
    obs, info = env.reset(seed=0)
    assert isinstance(obs, np.ndarray) and obs.dtype == np.float64 and obs.shape == (obs_dim,)
    assert isinstance(info, dict)
    assert env.observation_space.shape == (obs_dim,) and env.observation_space.dtype == np.float64
    assert env.action_space.shape == (act_dim,) and env.action_space.dtype == np.float32
    assert np.all(env.action_space.low == -1) and np.all(env.action_space.high == 1)
    assert obs in env.observation_space
    out = env.step(env.action_space.sample())
    assert len(out) == 5
    obs, reward, terminated, truncated, info = out
    assert obs.dtype == np.float64 and obs.shape == (obs_dim,)
    assert type(reward) is float and type(terminated) is bool and type(truncated) is bool
    # The reward is the sum of its terms, as gym's envs report them in info.
    assert reward == pytest.approx(info["reward_forward"] + info["reward_healthy"] + info["reward_ctrl"], abs=1e-12)
    assert info["x_velocity"] == pytest.approx((info["x_position"] - info["x_position_before"]) / env.constants["dt"])
    assert info["unstable"] is False and info["reward_ctrl"] <= 0


def test_d4rl_ids_make_their_env():
    env = edac.make("hopper-medium-replay-v2")
    assert env.spec.id == "hopper-medium-replay-v2" and env.constants["name"] == "hopper"
    assert env.spec.max_episode_steps == 1000


def test_seeding_is_deterministic():
    a, b = edac.make("walker2d"), edac.make("walker2d")
    obs_a, _ = a.reset(seed=5)
    obs_b, _ = b.reset(seed=5)
    assert np.array_equal(obs_a, obs_b)
    assert not np.array_equal(obs_a, b.reset(seed=6)[0])
    # reset() without a seed continues the seeded sequence: the same in both envs, a new episode each time.
    b.reset(seed=5)
    next_a, next_b = a.reset()[0], b.reset()[0]
    assert np.array_equal(next_a, next_b) and not np.array_equal(next_a, obs_a)
    # The same actions give the same trajectory.
    actions = np.random.default_rng(0).uniform(-1, 1, (50, 6))
    a.reset(seed=9)
    b.reset(seed=9)
    for action in actions:
        ra, rb = a.step(action), b.step(action)
        assert np.array_equal(ra[0], rb[0]) and ra[1:4] == rb[1:4]
        if ra[2] or ra[3]:
            break


def test_truncated_at_step_1000_not_terminated():
    env = edac.make("halfcheetah")  # never terminates: the time limit ends every episode
    env.reset(seed=1)
    zero = np.zeros(6)
    for t in range(1, 1000):
        _, _, terminated, truncated, _ = env.step(zero)
        assert not terminated and not truncated, f"ended at step {t}"
    _, _, terminated, truncated, info = env.step(zero)
    assert truncated and not terminated and info["elapsed_steps"] == 1000
    with pytest.raises(ValueError, match="call reset first"):
        env.step(zero)


def test_terminated_when_the_hopper_falls():
    env = edac.make("hopper")
    env.reset(seed=0)
    for t in range(1, 1001):
        _, reward, terminated, truncated, info = env.step(np.array([1.0, -1.0, 1.0]))
        if terminated or truncated:
            break
    assert terminated and not truncated and t < 1000
    assert info["reward_healthy"] == 1.0  # gym v2 pays the alive bonus on the terminal step too


def test_spaces_sample_and_seed():
    env = edac.make("hopper")
    space = env.action_space
    space.seed(3)
    first = [space.sample() for _ in range(5)]
    space.seed(3)
    assert all(np.array_equal(x, space.sample()) for x in first)
    assert all(x.dtype == np.float32 and x.shape == (3,) and x in space for x in first)
    assert space.seed(4) == [4]
    assert np.array([2.0, 0, 0], np.float32) not in space
    obs = env.observation_space.sample()
    assert obs.shape == (11,) and obs.dtype == np.float64 and np.all(np.isfinite(obs))
    assert not env.observation_space.is_bounded() and space.is_bounded()
    # Lists and tuples are cast to the space's dtype, as Gymnasium's Box does.
    assert [0.0, 0.0, 0.0] in space and first[0].tolist() in space and (0.5, -0.5, 1.0) in space
    assert [2.0, 0.0, 0.0] not in space and [0.0, 0.0] not in space and ["a", "b", "c"] not in space


def test_np_random_is_reseeded_by_reset_and_can_be_set():
    env = edac.make("hopper")
    env.reset(seed=1)
    a = env.np_random.random()
    env.reset(seed=1)
    assert env.np_random.random() == a == np.random.default_rng(1).random()
    env.reset()  # no seed: the generator goes on
    assert env.np_random.random() != a
    mine = np.random.default_rng(7)
    env.np_random = mine
    assert env.np_random is mine
    with pytest.raises(TypeError, match="numpy.random.Generator"):
        env.np_random = 3


def test_get_state_and_set_state():
    env = edac.make("hopper")
    env.reset(seed=2)
    for _ in range(10):
        env.step(np.full(3, 0.3))
    qpos, qvel = env.get_state()
    assert qpos.shape == (6,) and qvel.shape == (6,)
    after = env.step(np.full(3, -0.5))
    other = edac.make("hopper")
    other.reset(seed=77)
    other.set_state(qpos, qvel)
    # gym's observation is qpos without x, then qvel.
    assert np.array_equal(other._observation(), np.concatenate([qpos[1:], np.clip(qvel, -10, 10)]))
    again = other.step(np.full(3, -0.5))
    # The same physics from the same state (MuJoCo's solver warm start is not part of the state: last bits may differ).
    np.testing.assert_allclose(again[0], after[0], rtol=0, atol=1e-8)
    assert again[1] == pytest.approx(after[1], abs=1e-8)


def test_normalized_score():
    env = edac.make("hopper-medium-v2")
    low, high = env.constants["ref_min_score"], env.constants["ref_max_score"]
    assert env.normalized_score(low) == 0 and env.normalized_score(high) == pytest.approx(100)
    assert edac.normalized_score("hopper", high) == pytest.approx(100)
