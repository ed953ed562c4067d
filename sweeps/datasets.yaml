# The reproduction study's dataset comparison: EDAC on halfcheetah random, medium,
# medium-replay, full-replay and expert, each with its paper preset (N and eta per dataset),
# 4 seeds (the study found full-replay easiest and expert slowest to start). 20 runs.
name: datasets
grid:
  preset:
    - edac/halfcheetah-random
    - edac/halfcheetah-medium
    - edac/halfcheetah-medium-replay
    - edac/halfcheetah-full-replay
    - edac/halfcheetah-expert
  train_seed: [0, 1, 2, 3]
resources:
  cpus_per_run: 1
  mem: 8G
  time: "4-00:00:00"     # 3M updates at N = 10 take about a day on one core, longer with N (N = 500:
                         # weeks, docs/performance.md#past-two-cores); a task at its limit checkpoints and is requeued
