# Reproduction-study ablation on halfcheetah-medium: the temperature: learned (the paper), fixed at 0.1 and
# learned with a floor of 0.1 (0.1 is the study's starting temperature). 12 runs.
# Base: the paper's EDAC preset (N 10, eta 1, batch 256, 3000 epochs x 1000 updates); 4 seeds.
name: ablation-temperature
preset: edac/halfcheetah-medium
runs:
  - {temperature: learned}
  - {temperature: fixed, alpha: 0.1}
  - {temperature: learned-with-floor, alpha_min: 0.1}
grid:
  train_seed: [0, 1, 2, 3]
resources:
  cpus_per_run: 1
  mem: 8G
  time: "4-00:00:00"     # 3M updates at N = 10 take about a day on one core, longer with N (N = 500:
                         # weeks, docs/performance.md#past-two-cores); a task at its limit checkpoints and is requeued
