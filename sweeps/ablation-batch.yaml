# Reproduction-study ablation on halfcheetah-medium: batch 256 against 2048 (the study found 2048
# best for its shorter training budget). 8 runs.
# Base: the paper's EDAC preset (N 10, eta 1, batch 256, 3000 epochs x 1000 updates); 4 seeds.
name: ablation-batch
preset: edac/halfcheetah-medium
grid:
  batch_size: [256, 2048]
  train_seed: [0, 1, 2, 3]
resources:
  cpus_per_run: 1
  mem: 8G
  time: "4-00:00:00"     # 3M updates at N = 10 take about a day on one core, longer with N (N = 500:
                         # weeks, docs/performance.md#past-two-cores); a task at its limit checkpoints and is requeued
