"""A PyTorch-free offline-RL loop in NumPy: behaviour cloning by ridge regression on the D4RL
transitions of a halfcheetah-medium dataset, evaluated in the env from Python, reaches the
dataset's own normalised score. Data (compat.gym's get_dataset, compat.d4rl's
qlearning_dataset), env and normalised score work together as in a D4RL script."""
import numpy as np

import edac.compat.d4rl as d4rl
import edac.compat.gym as gym


def episode_returns(dataset):
    ends = np.flatnonzero(dataset["terminals"] | dataset["timeouts"])
    starts = np.r_[0, ends[:-1] + 1]
    return np.array([dataset["rewards"][s:e + 1].sum() for s, e in zip(starts, ends)])


def test_least_squares_bc_reaches_the_dataset_score(medium_dataset):
    env = gym.make("halfcheetah-medium-v2", dataset_path=str(medium_dataset))
    dataset_score = 100 * env.get_normalized_score(episode_returns(env.get_dataset()).mean())
    data = d4rl.qlearning_dataset(env)
    obs, actions = data["observations"].astype(np.float64), data["actions"].astype(np.float64)

    # Features: the normalised observation, 256 random ReLU features of it, a bias; targets: atanh(action).
    mean, std = obs.mean(0), obs.std(0) + 1e-6
    rng = np.random.default_rng(0)
    projection, offset = rng.normal(size=(obs.shape[1], 256)) / np.sqrt(obs.shape[1]), rng.normal(size=256)

    def features(x):
        z = (x - mean) / std
        return np.hstack([z, np.maximum(z @ projection + offset, 0), np.ones((len(z), 1))])

    f = features(obs)
    weights = np.linalg.solve(f.T @ f + 1e-3 * len(f) * np.eye(f.shape[1]), f.T @ np.arctanh(np.clip(actions, -0.999, 0.999)))

    scores = []
    for episode in range(3):
        if episode == 0:
            env.seed(100)
        o, done, total = env.reset(), False, 0.0
        while not done:
            o, reward, done, _ = env.step(np.tanh(features(o[None])[0] @ weights))
            total += reward
        scores.append(100 * env.get_normalized_score(total))
    assert 25 < dataset_score < 50
    assert np.mean(scores) > 0.85 * dataset_score, (scores, dataset_score)
