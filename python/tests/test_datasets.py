"""Datasets from Python: load_dataset against h5py's view of the file, qlearning_dataset against
D4RL's algorithm (a NumPy transcription of its loop) on the D4RL quirk files (v2 bools, float64,
(N, 1) shapes, missing timeouts), validation, and dataset names resolved as `edac train` does."""
import os

import h5py
import numpy as np
import pytest

import edac
import edac.compat.d4rl as d4rl
import edac.compat.gym as gym
from conftest import SOURCE_DIR, run_edac


def d4rl_qlearning_reference(dataset, terminate_on_end=False, max_episode_steps=1000):
    """D4RL's qlearning_dataset, step by step as d4rl/__init__.py runs it."""
    n = dataset["rewards"].shape[0]
    use_timeouts = "timeouts" in dataset
    obs_, next_obs_, action_, reward_, done_ = [], [], [], [], []
    episode_step = 0
    for i in range(n - 1):
        done_bool = bool(dataset["terminals"][i])
        final_timestep = dataset["timeouts"][i] if use_timeouts else episode_step == max_episode_steps - 1
        if (not terminate_on_end) and final_timestep:
            episode_step = 0
            continue
        if done_bool or final_timestep:
            episode_step = 0
        obs_.append(dataset["observations"][i].astype(np.float32))
        next_obs_.append(dataset["observations"][i + 1].astype(np.float32))
        action_.append(dataset["actions"][i].astype(np.float32))
        reward_.append(dataset["rewards"][i].astype(np.float32))
        done_.append(done_bool)
        episode_step += 1
    return {"observations": np.array(obs_), "actions": np.array(action_), "next_observations": np.array(next_obs_),
            "rewards": np.array(reward_), "terminals": np.array(done_)}


def h5py_dataset(path):
    """The file as D4RL's get_dataset returns it (rewards and flags squeezed to (N,))."""
    with h5py.File(path, "r") as f:
        out = {k: f[k][()] for k in ("observations", "actions", "rewards", "terminals", "timeouts") if k in f}
    for k in ("rewards", "terminals", "timeouts"):
        if k in out and out[k].ndim == 2:
            out[k] = out[k][:, 0]
    return out


def write_quirk_file(path, rows, float64=False, column_shapes=False, timeouts=True, terminal_rate=0.01, seed=0):
    """Hopper-shaped rows with the quirks of D4RL's published files."""
    rng = np.random.default_rng(seed)
    dtype = np.float64 if float64 else np.float32
    terminals = rng.random(rows) < terminal_rate
    timeout_flags = np.zeros(rows, dtype=bool)
    timeout_flags[np.arange(rows) % 700 == 699] = True
    timeout_flags &= ~terminals
    shape = (rows, 1) if column_shapes else (rows,)
    with h5py.File(path, "w") as f:
        f["observations"] = rng.uniform(-1, 1, (rows, 11)).astype(dtype)
        f["actions"] = rng.uniform(-1, 1, (rows, 3)).astype(dtype)
        f["rewards"] = rng.normal(1, 1, rows).astype(dtype).reshape(shape)
        f["terminals"] = terminals.reshape(shape)
        if timeouts:
            f["timeouts"] = timeout_flags.reshape(shape)


def assert_same_transitions(ours, reference):
    assert set(ours) == set(reference)
    for key in reference:
        assert ours[key].dtype == reference[key].dtype, key
        assert ours[key].shape == reference[key].shape, key
        assert np.array_equal(ours[key], reference[key]), key


def quirk_files(work):
    files = {}
    for name, kwargs in {
        "float64": dict(rows=1500, float64=True),
        "column_shapes": dict(rows=1500, column_shapes=True),
        # Without timeouts D4RL's step counter decides: episodes of 1000 rows, restarted by terminals.
        "no_timeouts": dict(rows=2600, timeouts=False, terminal_rate=0.0004),
        "no_timeouts_float64_columns": dict(rows=2100, timeouts=False, float64=True, column_shapes=True,
                                            terminal_rate=0.0004),
    }.items():
        path = work / f"quirk_{name}.hdf5"
        if not path.exists():
            write_quirk_file(path, **kwargs)
        files[name] = path
    return files


def test_load_dataset_equals_h5py(d4rl_file):
    ours = edac.load_dataset(str(d4rl_file))
    with h5py.File(d4rl_file, "r") as f:
        for key in ("observations", "actions", "next_observations", "rewards", "terminals", "timeouts",
                    "infos/qpos", "infos/qvel", "infos/action_log_probs"):
            assert np.array_equal(ours[key], f[key][()].astype(ours[key].dtype)), key
            assert ours[key].shape == f[key].shape, key
    assert ours["observations"].dtype == np.float32 and ours["terminals"].dtype == np.bool_
    assert ours["metadata/algorithm"] == "SAC" and ours["metadata/iteration"] == "7"
    assert ours["metadata/policy/nonlinearity"] == "relu"
    with h5py.File(d4rl_file, "r") as f:
        weight = f["metadata/policy/fc0/weight"][()]
    assert ours["metadata/policy/fc0/weight"].dtype == np.float32
    np.testing.assert_array_equal(ours["metadata/policy/fc0/weight"], weight)
    # Writable, as D4RL's arrays are (CORL normalises rewards in place).
    ours["rewards"] *= 2
    assert np.all(ours["rewards"] == 4.0)


@pytest.mark.parametrize("terminate_on_end", [False, True])
def test_qlearning_dataset_equals_d4rl_on_quirk_files(work, d4rl_file, terminate_on_end):
    files = {"v2_bools": d4rl_file, **quirk_files(work)}
    for name, path in files.items():
        reference = d4rl_qlearning_reference(h5py_dataset(path), terminate_on_end)
        assert_same_transitions(d4rl.qlearning_dataset(str(path), terminate_on_end=terminate_on_end), reference)
        # The same from a get_dataset dict, as scripts call qlearning_dataset(env, dataset).
        from_dict = d4rl.qlearning_dataset(None, dataset=edac.load_dataset(str(path)), terminate_on_end=terminate_on_end)
        assert_same_transitions(from_dict, reference)


def test_qlearning_dataset_counts_the_d4rl_quirks(work, d4rl_file):
    t = d4rl.qlearning_dataset(str(d4rl_file))
    # 25 rows: the last is dropped, and so is the timed-out row 19; row 9's terminal is kept.
    assert len(t["rewards"]) == 23 and t["terminals"].sum() == 1
    no_timeouts = d4rl.qlearning_dataset(str(quirk_files(work)["no_timeouts"]))
    assert len(no_timeouts["rewards"]) < 2599  # rows at the counter's episode ends are skipped


def test_minari_dataset(minari_dir):
    ours = edac.load_dataset(str(minari_dir))
    assert ours["observations"].shape[1] == 11 and ours["observations"].shape[0] == len(ours["rewards"])
    t = d4rl.qlearning_dataset(str(minari_dir))
    assert len(t["rewards"]) == 4 + 6 + 3  # every step of every episode, with its true next observation
    assert edac.validate_dataset(str(minari_dir))["format"] == "minari"


def test_validate_dataset(d4rl_file, hostile_dir):
    summary = edac.validate_dataset(str(d4rl_file), env="hopper")
    assert summary["rows"] == 25 and summary["env"] == "hopper" and summary["format"] == "d4rl"
    with pytest.raises(edac.Error, match="observations"):
        edac.validate_dataset(str(d4rl_file), env="halfcheetah")  # 11-d observations, not 17
    with pytest.raises(ValueError, match="float32"):
        edac.load_dataset(str(hostile_dir / "float64.hdf5"))  # 1e300 at row 3 is outside float32's range
    with pytest.raises(ValueError, match="huge.hdf5"):
        edac.load_dataset(str(hostile_dir / "huge.hdf5"))


def test_missing_dataset_file(tmp_path):
    missing = str(tmp_path / "nothing.hdf5")
    with pytest.raises(FileNotFoundError, match="nothing.hdf5"):
        edac.load_dataset(missing)
    with pytest.raises(FileNotFoundError):
        d4rl.qlearning_dataset(missing)


def test_dataset_names_resolve_as_edac_train(tmp_path, d4rl_file):
    data_dir = tmp_path / "datasets"
    data_dir.mkdir()
    with pytest.raises(FileNotFoundError, match="edac collect dataset hopper medium"):
        edac.resolve_dataset("hopper-medium-v2", str(data_dir))
    os.symlink(d4rl_file, data_dir / "hopper_medium-v2.hdf5")  # D4RL's file name
    assert edac.resolve_dataset("hopper-medium-v2", str(data_dir)) == str(data_dir / "hopper_medium-v2.hdf5")
    env = gym.make("hopper-medium-v2", data_dir=str(data_dir))
    assert np.array_equal(env.get_dataset()["observations"], edac.load_dataset(str(d4rl_file))["observations"])
    assert_same_transitions(d4rl.qlearning_dataset(env), d4rl_qlearning_reference(h5py_dataset(d4rl_file)))
    with pytest.raises(ValueError, match="not a D4RL task"):
        edac.resolve_dataset("hopper")


def test_home_dataset_lookup(tmp_path, d4rl_file, monkeypatch):
    monkeypatch.setenv("HOME", str(tmp_path))
    with pytest.raises(FileNotFoundError, match=r"\.d4rl/datasets"):
        gym.make("walker2d-expert-v2").get_dataset()
    (tmp_path / ".edac" / "datasets").mkdir(parents=True)
    os.symlink(d4rl_file, tmp_path / ".edac" / "datasets" / "hopper-expert-v2.hdf5")
    assert gym.make("hopper-expert-v2").get_dataset()["rewards"].shape == (25,)


def rlkit_policy(group):
    """D4RL's behaviour policy from a file's metadata/policy group, run as rlkit's
    TanhGaussianPolicy runs it (PyTorch (out, in) weights): the mean and log-std of u, a = tanh(u)."""
    layers = sorted((k for k in group if k.startswith("fc")), key=lambda k: int(k[2:]))
    low, high = float(group["log_std_min"][()]), float(group["log_std_max"][()])

    def head(observations):
        h = observations.astype(np.float64)
        for name in layers:
            h = np.maximum(h @ group[name]["weight"][:].T + group[name]["bias"][:], 0.0)
        mean = h @ group["last_fc/weight"][:].T + group["last_fc/bias"][:]
        log_std = np.clip(h @ group["last_fc_log_std/weight"][:].T + group["last_fc_log_std/bias"][:], low, high)
        return mean, log_std

    return head


def test_medium_file_holds_its_behaviour_policy_as_d4rl_does(medium_dataset):
    """The policy in metadata/policy/ is the one that made the rows: its deterministic action is
    the shipped policy's, and the log-probability it gives the file's own actions is the file's
    infos/action_log_probs (D4RL's relation between the two)."""
    with h5py.File(medium_dataset, "r") as f:
        group = f["metadata/policy"]
        assert group["nonlinearity"][()] == b"relu" and group["output_distribution"][()] == b"tanh_gaussian"
        assert group["fc0/weight"].shape == (256, 17) and group["last_fc/weight"].shape == (6, 256)
        assert f["metadata/iteration"].dtype == np.int32
        observations = f["observations"][:200]
        mean, log_std = rlkit_policy(group)(observations)
        actions = f["actions"][:200].astype(np.float64)
        log_probs = f["infos/action_log_probs"][:200]
        policy_file = f["metadata/policy_file"][()].decode()
        iteration = int(f["metadata/iteration"][()])
        # load_dataset gives the group as D4RL's get_dataset does: one array per key.
        ours = edac.load_dataset(medium_dataset)
        for key in ("fc0/weight", "fc1/bias", "last_fc_log_std/weight"):
            np.testing.assert_array_equal(ours["metadata/policy/" + key], group[key][:])
        assert ours["metadata/policy/nonlinearity"] == "relu"
    shipped = edac.Policy.load(os.path.join(SOURCE_DIR, "policies", "halfcheetah", policy_file))
    assert iteration == int(shipped.metadata["steps"]) // 1000
    # edac dataset policy: the file's policy as an actor file, acting as the shipped one.
    extracted = os.path.join(os.path.dirname(medium_dataset), "extracted-medium.safetensors")
    run_edac("dataset", "policy", medium_dataset, "--out", extracted, "--overwrite")
    policy = edac.Policy.load(extracted)
    assert policy.metadata["env"] == "halfcheetah" and policy.metadata["d4rl_iteration"] == str(iteration)
    assert np.array_equal(policy.act(observations), shipped.act(observations))
    # The same from Python, without a file between.
    direct = edac.Policy.from_dataset(medium_dataset)
    assert direct.to_arrays().keys() == shipped.to_arrays().keys()
    for key, array in direct.to_arrays().items():
        assert np.array_equal(array, shipped.to_arrays()[key]), key
    np.testing.assert_allclose(np.tanh(mean), shipped.act(observations), atol=1e-5)
    # log π(a|s) = Σ log N(atanh a; μ, σ) − log(1 − a² + 1e-6); atanh loses digits near ±1, so
    # only actions inside ±0.99 are compared.
    inside = np.all(np.abs(actions) < 0.99, axis=1)
    assert inside.sum() > 20
    u = np.arctanh(actions)
    gaussian = -0.5 * ((u - mean) / np.exp(log_std)) ** 2 - log_std - 0.5 * np.log(2 * np.pi)
    recomputed = np.sum(gaussian - np.log(1 - actions**2 + 1e-6), axis=1)
    np.testing.assert_allclose(recomputed[inside], log_probs[inside], rtol=1e-3, atol=1e-3)


def test_a_dataset_without_a_behaviour_policy_is_refused(d4rl_file, tmp_path):
    with pytest.raises(edac.Error, match=r"metadata/policy/fc0/bias is missing"):
        edac.Policy.from_dataset(d4rl_file)  # one layer of a policy: named by its missing key
    path = tmp_path / "hopper_random-v2.hdf5"
    run_edac("collect", "dataset", "hopper", "random", "--size", 1200, "--out", path)
    with pytest.raises(edac.Error, match="has no behaviour policy"):
        edac.Policy.from_dataset(path)
