# Reproduction-study ablation on halfcheetah-medium: the ensemble reduction: the minimum (the paper),
# mean - 4.2 std (the study's setting), the median and exponential weighting (softmin with
# T = 1: our choice, the study's code could not select it). 16 runs.
# Base: the paper's EDAC preset (N 10, eta 1, batch 256, 3000 epochs x 1000 updates); 4 seeds.
name: ablation-reduction
preset: edac/halfcheetah-medium
grid:
  reduction: [min, mean-4.2, median, exponential-1]
  train_seed: [0, 1, 2, 3]
resources:
  cpus_per_run: 1
  mem: 8G
  time: "4-00:00:00"     # 3M updates at N = 10 take about a day on one core, longer with N (N = 500:
                         # weeks, docs/performance.md#past-two-cores); a task at its limit checkpoints and is requeued
