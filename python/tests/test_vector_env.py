"""make_vec's reset(seed=..., options=...) as Gymnasium's vector envs take them, its info in
Gymnasium's vector-info layout, and results that later steps leave as they were."""
import numpy as np
import pytest

import edac


def first_obs(name, seed, episodes=1):
    """The first observation of episode `episodes` - 1 of `seed` in a single env."""
    env = edac.make(name)
    obs, _ = env.reset(seed=seed)
    for _ in range(episodes - 1):
        obs, _ = env.reset()
    return obs


def test_int_seed_gives_copy_i_seed_plus_i():
    vec = edac.make_vec("hopper", 3)
    obs, info = vec.reset(seed=40)
    assert np.array_equal(obs, np.stack([first_obs("hopper", 40 + i) for i in range(3)]))
    assert info["episode_seed"].shape == (3,) and info["_episode_seed"].all()
    again, _ = edac.make_vec("hopper", 3).reset(seed=[40, 41, 42])
    assert np.array_equal(again, obs)


def test_list_of_seeds_one_per_copy_and_none_goes_on():
    vec = edac.make_vec("walker2d", 2)
    obs, _ = vec.reset(seed=[9, 5])
    assert np.array_equal(obs[0], first_obs("walker2d", 9)) and np.array_equal(obs[1], first_obs("walker2d", 5))
    # None: that copy starts its seed's next episode; the other starts again from its new seed.
    obs, _ = vec.reset(seed=(None, 9))
    assert np.array_equal(obs[0], first_obs("walker2d", 9, episodes=2)) and np.array_equal(obs[1], first_obs("walker2d", 9))
    # Stepping continues the same episodes as single envs.
    single = edac.make("walker2d")
    single.reset(seed=9)
    action = np.full((2, 6), 0.3)
    vec_obs, rewards, *_ = vec.step(action)
    o, r, *_ = single.step(action[1])
    assert np.array_equal(vec_obs[1], o) and rewards[1] == r


def test_bad_seeds_and_options_are_refused_by_name():
    vec = edac.make_vec("hopper", 2)
    with pytest.raises(edac.Error, match=r"list of 3 seeds; the vector env has 2 copies"):
        vec.reset(seed=[1, 2, 3])
    with pytest.raises(TypeError, match=r"seed\[1\]: seed must be an int \(or None\), not float"):
        vec.reset(seed=[1, 2.5])
    with pytest.raises(TypeError, match=r"seed\[0\]: seed must be an int \(or None\), not str"):
        vec.reset(seed=["1", 2])
    with pytest.raises(edac.Error, match=r"seed\[0\]: seed -1 is outside \[0, 2\*\*64\)"):
        vec.reset(seed=[-1, 2])
    with pytest.raises(edac.Error, match=r"the last copy's seed\) is outside \[0, 2\*\*64\)"):
        vec.reset(seed=2**64 - 1)
    with pytest.raises(TypeError, match="seed must be an int"):
        vec.reset(seed=np.array([1, 2]))
    with pytest.raises(edac.Error, match="no options"):
        vec.reset(options={"init": 1})
    with pytest.raises(TypeError, match="options must be a dict or None"):
        vec.reset(options=[1])
    obs, _ = vec.reset(seed=3, options={})
    assert np.array_equal(obs[0], first_obs("hopper", 3))


def test_info_has_gymnasiums_vector_layout():
    vec = edac.make_vec("hopper", 2)
    vec.reset(seed=0)
    _, rewards, _, _, info = vec.step(np.zeros((2, 3)))
    for key in ["reward_forward", "reward_healthy", "reward_ctrl", "x_position_before", "x_position", "x_velocity",
                "unstable", "elapsed_steps", "final_observation", "final_info"]:
        assert info[key].shape[0] == 2 and info["_" + key].shape == (2,) and info["_" + key].dtype == np.bool_
    assert info["_reward_forward"].all() and not info["_final_observation"].any() and not info["_final_info"].any()
    assert info["final_info"].dtype == object and list(info["final_info"]) == [None, None]
    assert np.array_equal(rewards, info["reward_forward"] + info["reward_healthy"] + info["reward_ctrl"])
    assert info["elapsed_steps"].dtype == np.int64 and list(info["elapsed_steps"]) == [1, 1]


def test_autoreset_mode_is_gymnasiums_enum_where_gymnasium_has_one(monkeypatch):
    """Gymnasium 1.1's vector wrappers check metadata["autoreset_mode"] is an AutoresetMode;
    without Gymnasium it is the mode's name. (A stand-in module: Gymnasium is not installed here.)"""
    import enum
    import sys
    import types

    assert edac.make_vec("hopper", 1, autoreset_mode="next-step").metadata["autoreset_mode"] == "next-step"

    class AutoresetMode(enum.Enum):
        NEXT_STEP = "NextStep"
        SAME_STEP = "SameStep"
        DISABLED = "Disabled"

    gymnasium = types.ModuleType("gymnasium")
    gymnasium.vector = types.ModuleType("gymnasium.vector")
    gymnasium.vector.AutoresetMode = AutoresetMode
    monkeypatch.setitem(sys.modules, "gymnasium", gymnasium)
    monkeypatch.setitem(sys.modules, "gymnasium.vector", gymnasium.vector)
    assert edac.make_vec("hopper", 1, autoreset_mode="next-step").metadata["autoreset_mode"] is AutoresetMode.NEXT_STEP
    vec = edac.make_vec("hopper", 1, autoreset_mode=AutoresetMode.SAME_STEP)
    assert vec.metadata["autoreset_mode"] is AutoresetMode.SAME_STEP
    with pytest.raises(edac.Error, match="autoreset_mode 'Disabled' is not one of"):
        edac.make_vec("hopper", 1, autoreset_mode=AutoresetMode.DISABLED)
    with pytest.raises(TypeError, match="autoreset_mode must be"):
        edac.make_vec("hopper", 1, autoreset_mode=1)


def test_results_are_not_overwritten_by_later_steps():
    vec = edac.make_vec("hopper", 2)
    vec.reset(seed=1)
    first = vec.step(np.ones((2, 3)))
    kept = [np.copy(x) for x in first[:4]] + [{k: np.copy(v) for k, v in first[4].items()}]
    for _ in range(3):
        vec.step(-np.ones((2, 3)))
    for was, now in zip(kept[:4], first[:4]):
        assert np.array_equal(was, now)
    for key, value in kept[4].items():
        assert np.array_equal(first[4][key], value)
    # A user writing into a result does not change the next step's.
    first[0][:] = np.nan
    first[4]["reward_forward"][:] = np.nan
    obs, _, _, _, info = vec.step(np.zeros((2, 3)))
    assert np.isfinite(obs).all() and np.isfinite(info["reward_forward"]).all()
    with pytest.raises(ValueError):
        info["_reward_forward"][0] = False  # the shared all-true masks are read-only


def test_calls_from_two_threads_take_turns():
    """Two Python threads stepping one VectorEnv: each call runs whole, one after the other (the
    pool serves one round at a time), so with the same action in every call the copies end where
    one thread's as many steps take them."""
    import threading

    action = np.full((2, 3), 0.2)
    shared = edac.make_vec("hopper", 2, threads=2)
    shared.reset(seed=3)
    errors = []

    def steps():
        try:
            for _ in range(150):
                shared.step(action)
        except Exception as e:  # noqa: BLE001 - the test reports whatever a thread raised
            errors.append(e)

    workers = [threading.Thread(target=steps) for _ in range(2)]
    for w in workers:
        w.start()
    for w in workers:
        w.join(timeout=120)
    assert not errors and not any(w.is_alive() for w in workers)
    alone = edac.make_vec("hopper", 2, threads=2)
    alone.reset(seed=3)
    for _ in range(300):
        alone.step(action)
    assert np.array_equal(shared.step(action)[0], alone.step(action)[0])


def test_more_threads_than_copies_are_not_started():
    assert edac.make_vec("hopper", 2, threads=16).threads == 2
    assert edac.make_vec("hopper", 3, threads=2).threads == 2
