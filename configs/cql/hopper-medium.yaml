# CQL on hopper-medium-v2 as CORL's MuJoCo configs (docs/algorithms.md#cql): 1M updates, normalised states.
algorithm: "cql"
actor_learning_rate: 3e-05
critic_learning_rate: 0.0003
alpha_learning_rate: 3e-05
cql_n_actions: 10
cql_temp: 1.0
cql_alpha: 10.0
cql_importance_sample: true
backup_entropy: false
orthogonal_init: true
q_n_hidden_layers: 3
normalize: true
normalize_reward: true
# CORL's cql.py declares reward_scale and reward_bias twice; the later 5.0 and -1.0 are what its
# hopper-medium run used, on top of the normalisation.
reward_scale: 5.0
reward_bias: -1.0
num_epochs: 1000
eval_every: 5
env_name: "hopper-medium-v2"
batch_size: 256
gamma: 0.99
tau: 0.005
hidden_dim: 256
num_updates_on_epoch: 1000
eval_episodes: 10
train_seed: 10
eval_seed: 42
