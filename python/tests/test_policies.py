"""edac.Policy: a shipped policy acting from Python gives exactly `edac eval`'s episodes;
batches; an actor to and from arrays (and CORL's PyTorch layout) written as a file `edac eval` reads."""
import json
import os

import numpy as np
import pytest

import edac
import edac.compat.corl as corl
from conftest import SOURCE_DIR, run_edac

HOPPER_EXPERT = os.path.join(SOURCE_DIR, "policies", "hopper", "expert.safetensors")


def python_returns(policy, env_id, seed, episodes):
    env = edac.make(env_id)
    returns = []
    for episode in range(episodes):
        obs, _ = env.reset(seed=seed) if episode == 0 else env.reset()
        total, done = 0.0, False
        while not done:
            obs, reward, terminated, truncated, _ = env.step(policy.act(obs))
            total += reward
            done = terminated or truncated
        returns.append(total)
    return returns


def test_shipped_policy_equals_edac_eval():
    policy = edac.Policy.load(HOPPER_EXPERT)
    assert policy.obs_dim == 11 and policy.act_dim == 3 and policy.metadata["env"].startswith("hopper")
    cli = json.loads(run_edac("eval", HOPPER_EXPERT, "--episodes", 2, "--seed", 42, "--envs", 1, "--json"))
    # Episode j of `edac eval --seed S` is reset(seed=S) then j − 1 reset()s: the same returns, bit for bit.
    assert python_returns(policy, "hopper", 42, 2) == cli["returns"]


def test_act_one_observation_or_a_batch():
    policy = edac.Policy.load(HOPPER_EXPERT)
    batch = np.random.default_rng(0).normal(size=(7, 11))
    actions = policy.act(batch)
    assert actions.shape == (7, 3) and actions.dtype == np.float32 and np.all(np.abs(actions) <= 1)
    one = policy.act(batch[2])
    assert one.shape == (3,)
    np.testing.assert_allclose(actions[2], one, atol=1e-6)
    assert policy.act(batch.astype(np.float32)).shape == (7, 3)


def test_arrays_round_trip_and_edac_eval(tmp_path):
    policy = edac.Policy.load(HOPPER_EXPERT)
    arrays = policy.to_arrays()
    assert arrays["actor.hidden.0.weight"].shape == (11, policy.hidden[0])
    assert arrays["actor.mean.weight"].shape == (policy.hidden[-1], 3)
    # Through CORL's PyTorch layout and back: the same network.
    rebuilt = edac.Policy.from_arrays(corl.actor_arrays(corl.state_dict(arrays)),
                                      metadata={"max_action": str(policy.max_action)})
    obs = np.random.default_rng(1).normal(size=(5, 11))
    assert np.array_equal(rebuilt.act(obs), policy.act(obs))
    path = tmp_path / "exported.safetensors"
    rebuilt.save(str(path), metadata={"env": "hopper-expert-v2", "source": "test"})
    cli = json.loads(run_edac("eval", path, "--episodes", 1, "--seed", 3, "--envs", 1, "--json"))
    original = json.loads(run_edac("eval", HOPPER_EXPERT, "--episodes", 1, "--seed", 3, "--envs", 1, "--json"))
    assert cli["returns"] == original["returns"]
    assert edac.Policy.load(str(path)).metadata["source"] == "test"


def test_bad_arrays_are_refused():
    arrays = edac.Policy.load(HOPPER_EXPERT).to_arrays()
    wrong = dict(arrays)
    wrong["actor.mean.bias"] = np.zeros(4, np.float32)
    with pytest.raises(ValueError, match="actor.mean.bias"):
        edac.Policy.from_arrays(wrong)
    missing = {k: v for k, v in arrays.items() if k != "actor.log_std.weight"}
    with pytest.raises(ValueError, match="log_std"):
        edac.Policy.from_arrays(missing)
    nan = dict(arrays)
    nan["actor.hidden.0.bias"] = np.full_like(arrays["actor.hidden.0.bias"], np.nan)
    with pytest.raises(ValueError, match="not finite"):
        edac.Policy.from_arrays(nan)
    with pytest.raises(FileNotFoundError, match="no_such_policy"):
        edac.Policy.load("no_such_policy.safetensors")
    # An array the actor does not read is refused by name, not dropped.
    for name in ("actor.mean.wieght", "critic.0.weight"):
        with pytest.raises(ValueError, match=f"'{name}' is not"):
            edac.Policy.from_arrays(dict(arrays, **{name: arrays["actor.mean.weight"]}))
    transposed = dict(arrays, **{"actor.hidden.0.weight": arrays["actor.hidden.0.weight"].T.copy()})
    with pytest.raises(ValueError, match=r"arrays\['actor.hidden.0.weight'\] has shape \(256, 11\).*pass its transpose"):
        edac.Policy.from_arrays(transposed)
