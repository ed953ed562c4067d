# bf16 against fp32 (docs/performance.md#bf16-training): EDAC with the paper's halfcheetah-medium
# preset, 50 000 updates (50 epochs x 1000), evaluated every 5 epochs with 10 episodes, two
# train seeds in each precision. bf16 passes if its curve lies within the seed-to-seed spread of
# fp32's. 4 runs:
#   edac sweep sweeps/precision-bf16-vs-fp32.yaml --jobs 2
#   edac report runs/precision-bf16-vs-fp32 --group-by precision --out runs/precision-bf16-vs-fp32/report
name: precision-bf16-vs-fp32
preset: edac/halfcheetah-medium
base:
  num_epochs: 50
  num_updates_on_epoch: 1000
  eval_every: 5
  eval_episodes: 10
grid:
  precision: [fp32, bf16]
  train_seed: [0, 1]
resources:
  cpus_per_run: 1
  mem: 4G
  time: "12:00:00"
