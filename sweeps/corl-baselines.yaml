# CORL's baselines on the same 9 tasks: CQL and BC with CORL's settings (the cql/* and bc/*
# presets: 1M updates), 4 seeds. 72 runs.
name: corl-baselines
grid:
  preset:
    - cql/halfcheetah-medium
    - cql/halfcheetah-medium-replay
    - cql/halfcheetah-medium-expert
    - cql/hopper-medium
    - cql/hopper-medium-replay
    - cql/hopper-medium-expert
    - cql/walker2d-medium
    - cql/walker2d-medium-replay
    - cql/walker2d-medium-expert
    - bc/halfcheetah-medium
    - bc/halfcheetah-medium-replay
    - bc/halfcheetah-medium-expert
    - bc/hopper-medium
    - bc/hopper-medium-replay
    - bc/hopper-medium-expert
    - bc/walker2d-medium
    - bc/walker2d-medium-replay
    - bc/walker2d-medium-expert
  train_seed: [0, 1, 2, 3]
resources:
  cpus_per_run: 1
  mem: 8G
  time: "4-00:00:00"     # 3M updates at N = 10 take about a day on one core, longer with N (N = 500:
                         # weeks, docs/performance.md#past-two-cores); a task at its limit checkpoints and is requeued
