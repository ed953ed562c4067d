#!/usr/bin/env python3
"""Writes configs/<algorithm>/<env>-<kind>.yaml: the presets of `edac train --preset`.

SAC-N and EDAC use the paper's per-dataset N and eta (docs/algorithms.md#per-dataset-n-and-eta:
the LB-SAC configs' values, which CORL confirms for medium, medium-replay and medium-expert) with
the paper's common settings (docs/algorithms.md#common-settings: 3000 epochs x 1000 updates,
evaluation every 5 epochs, 10 episodes). CQL follows CORL's MuJoCo configs (docs/algorithms.md#cql)
and BC CORL's any-percent BC (docs/algorithms.md#behaviour-cloning: 1M updates, normalised
states). Run it again after changing the tables; CMake builds the files into the binary.
"""
import os

ENVS = ["halfcheetah", "hopper", "walker2d"]
KINDS = ["random", "medium", "expert", "medium-expert", "medium-replay", "full-replay"]

SACN_N = {
    "halfcheetah": dict.fromkeys(KINDS, 10),
    "hopper": {"random": 500, "medium": 500, "expert": 500, "medium-expert": 200, "medium-replay": 200,
               "full-replay": 200},
    "walker2d": {**dict.fromkeys(KINDS, 20), "expert": 100},
}
EDAC_N = {"halfcheetah": 10, "hopper": 50, "walker2d": 10}
EDAC_ETA = {
    "halfcheetah": {"random": 0.0, "medium": 1.0, "expert": 1.0, "medium-expert": 5.0, "medium-replay": 1.0,
                    "full-replay": 1.0},
    "hopper": {**dict.fromkeys(KINDS, 1.0), "random": 0.0},
    "walker2d": {**dict.fromkeys(KINDS, 1.0), "expert": 5.0, "medium-expert": 5.0},
}


def write(path, header, keys):
    os.makedirs(os.path.dirname(path), exist_ok=True)
    with open(path, "w") as f:
        f.write("".join(f"# {line}\n" for line in header))
        for k, v in keys:
            if isinstance(v, bool):
                v = "true" if v else "false"
            elif isinstance(v, str):
                v = f'"{v}"'
            f.write(f"{k}: {v}\n")


def main():
    root = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "configs")
    for env in ENVS:
        for kind in KINDS:
            task = f"{env}-{kind}-v2"
            common = [("env_name", task), ("batch_size", 256), ("gamma", 0.99), ("tau", 0.005),
                      ("hidden_dim", 256), ("num_epochs", 3000), ("num_updates_on_epoch", 1000),
                      ("eval_every", 5), ("eval_episodes", 10), ("train_seed", 10), ("eval_seed", 42)]
            lrs = [("actor_learning_rate", 0.0003), ("critic_learning_rate", 0.0003), ("alpha_learning_rate", 0.0003)]
            write(f"{root}/sac-n/{env}-{kind}.yaml",
                  [f"SAC-N on {task}: N from the paper's per-dataset table (docs/algorithms.md#per-dataset-n-and-eta)."],
                  [("algorithm", "sac-n"), ("num_critics", SACN_N[env][kind]), ("eta", 0.0)] + lrs + common)
            write(f"{root}/edac/{env}-{kind}.yaml",
                  [f"EDAC on {task}: N and eta from the paper's per-dataset table (docs/algorithms.md#per-dataset-n-and-eta)."],
                  [("algorithm", "edac"), ("num_critics", EDAC_N[env]), ("eta", EDAC_ETA[env][kind])] + lrs + common)
            cql_common = [c for c in common if c[0] not in ("num_epochs", "eval_every")]
            write(f"{root}/cql/{env}-{kind}.yaml",
                  [f"CQL on {task} as CORL's MuJoCo configs (docs/algorithms.md#cql): 1M updates, normalised states."],
                  [("algorithm", "cql"), ("actor_learning_rate", 3e-05), ("critic_learning_rate", 0.0003),
                   ("alpha_learning_rate", 3e-05), ("cql_n_actions", 10), ("cql_temp", 1.0), ("cql_alpha", 10.0),
                   ("cql_importance_sample", True), ("backup_entropy", False), ("orthogonal_init", True),
                   ("q_n_hidden_layers", 3), ("normalize", True),
                   ("normalize_reward", env == "hopper" and kind == "medium"),
                   ("num_epochs", 1000), ("eval_every", 5)] + cql_common)
            write(f"{root}/bc/{env}-{kind}.yaml",
                  [f"BC on {task}: maximum likelihood of the dataset actions, 1M updates, normalised states",
                   "(CORL's any-percent BC: two hidden layers of 256, lr 3e-4)."],
                  [("algorithm", "bc"), ("actor_learning_rate", 0.0003), ("num_hidden_layers", 2),
                   ("normalize", True), ("num_epochs", 1000), ("eval_every", 5)] + cql_common)


if __name__ == "__main__":
    main()
