"""What the sweep tests share: one tiny training set-up, so that the local and Slurm backends
train the very same runs and can be compared bit for bit, and the small dataset it trains on."""
import os
import subprocess


def tiny_base(dataset, epochs=10):
    """A sweep file's base: a 2-critic, 32-unit EDAC on `dataset`, `epochs` × 40 updates, evaluated
    (2 episodes) and checkpointed every epoch."""
    return f"""base:
  dataset: {dataset}
  env_name: halfcheetah-medium-v2
  num_critics: 2
  hidden_dim: 32
  num_hidden_layers: 2
  q_n_hidden_layers: 2
  batch_size: 32
  num_epochs: {epochs}
  num_updates_on_epoch: 40
  eval_every: 1
  eval_episodes: 2
  checkpoint_every: 1
"""


def make_tiny_dataset(edac, repo, path):
    """3000 rows of halfcheetah-medium from the shipped medium policy at `path`."""
    r = subprocess.run([edac, "collect", "dataset", "halfcheetah", "medium", "--size", "3000", "--seed", "1", "--out", path,
                        "--medium-policy", os.path.join(repo, "policies/halfcheetah/medium.safetensors")],
                       stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    if r.returncode != 0:
        print("FAIL: edac collect dataset exited %d:\n%s" % (r.returncode, r.stdout))
        raise SystemExit(1)
    return path
