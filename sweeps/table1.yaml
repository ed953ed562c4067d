# The paper's Table 1 grid (An et al. 2021) on the 9 Gym-MuJoCo v2 tasks CORL also reports:
# EDAC and SAC-N with their per-dataset presets (N and eta from the paper), 3000 epochs x 1000
# updates, 4 seeds. 72 runs. edac report compares them with the paper's and CORL's numbers.
name: table1
grid:
  preset:
    - edac/halfcheetah-medium
    - edac/halfcheetah-medium-replay
    - edac/halfcheetah-medium-expert
    - edac/hopper-medium
    - edac/hopper-medium-replay
    - edac/hopper-medium-expert
    - edac/walker2d-medium
    - edac/walker2d-medium-replay
    - edac/walker2d-medium-expert
    - sac-n/halfcheetah-medium
    - sac-n/halfcheetah-medium-replay
    - sac-n/halfcheetah-medium-expert
    - sac-n/hopper-medium
    - sac-n/hopper-medium-replay
    - sac-n/hopper-medium-expert
    - sac-n/walker2d-medium
    - sac-n/walker2d-medium-replay
    - sac-n/walker2d-medium-expert
  train_seed: [0, 1, 2, 3]
resources:
  cpus_per_run: 1
  mem: 8G
  time: "4-00:00:00"     # 3M updates at N = 10 take about a day on one core, longer with N (N = 500:
                         # weeks, docs/performance.md#past-two-cores); a task at its limit checkpoints and is requeued
