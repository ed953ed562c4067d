# The first real sweep: EDAC (N 10, eta 1) and SAC-N (N 10) on halfcheetah-medium, train
# seeds 0 and 1, 500 000 updates each (500 epochs x 1000), evaluated every 5 epochs (5000
# updates) with 10 episodes. In bf16: about twice as fast, and the long-run check of bf16 that
# the 50k-update precision sweep cannot be (docs/performance.md#bf16-training). 4 runs, about
# 4.5 h (EDAC) and 2.5 h (SAC-N) each on one core, two side by side on 2 cores:
#   edac sweep sweeps/first-real-sweep.yaml --jobs 2      (Ctrl-C checkpoints; the same command resumes)
#   edac report runs/first-real-sweep --out runs/first-real-sweep/report
name: first-real-sweep
base:
  precision: bf16
  num_critics: 10
  num_epochs: 500
  num_updates_on_epoch: 1000
  eval_every: 5
  eval_episodes: 10
runs:
  - {preset: edac/halfcheetah-medium, eta: 1}
  - {preset: sac-n/halfcheetah-medium}
grid:
  train_seed: [0, 1]
resources:
  cpus_per_run: 1
  mem: 4G
  time: "1-00:00:00"
