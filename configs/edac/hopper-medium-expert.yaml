# EDAC on hopper-medium-expert-v2: N and eta from the paper's per-dataset table (docs/algorithms.md#per-dataset-n-and-eta).
algorithm: "edac"
num_critics: 50
eta: 1.0
actor_learning_rate: 0.0003
critic_learning_rate: 0.0003
alpha_learning_rate: 0.0003
env_name: "hopper-medium-expert-v2"
batch_size: 256
gamma: 0.99
tau: 0.005
hidden_dim: 256
num_epochs: 3000
num_updates_on_epoch: 1000
eval_every: 5
eval_episodes: 10
train_seed: 10
eval_seed: 42
