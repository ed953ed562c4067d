#!/usr/bin/env bash
# The main job of README.md, on a fresh Debian 12 machine, in about ten minutes on 2 cores after
# the build: installs and builds the edac command (scripts/setup.sh), makes a halfcheetah-random
# dataset (uniform random actions, 200 000 rows: a fifth of D4RL's file), trains EDAC on it
# with the paper's settings for this dataset (N = 10 critics, eta = 0), and prints, side by
# side, the random policy, the dataset itself and the trained policy, with the learning curve:
# from data in which the cheetah never runs, it learns to run (docs/results.md#the-main-job);
# ends with the learning curve's figure (edac plot) and the dashboard's command.
#   scripts/main_job.sh [UPDATES]      default 16000 (the curve leaves its early dip at 12 000-14 000)
set -euo pipefail
cd "$(dirname "$0")/.."
updates="${1:-16000}"
epochs=$(( (updates + 999) / 1000 ))
echo "== setup: Debian packages and the build"
scripts/setup.sh

data_dir="${HOME}/.edac/datasets"
# The name `edac train` looks up for halfcheetah-random-v2, so that the presets find it too.
dataset="${data_dir}/halfcheetah-random.hdf5"
mkdir -p "${data_dir}"
echo "== the dataset: ${dataset}"
if [ ! -f "${dataset}" ]; then
  build/edac collect dataset halfcheetah random --size 200000 --seed 0 --out "${dataset}"
else
  echo "(made by an earlier run)"
fi
build/edac dataset info "${dataset}" --json > /tmp/edac-main-job-dataset.json

echo "== a random policy, 10 episodes"
build/edac env run halfcheetah --policy random --episodes 10 --json > /tmp/edac-main-job-random.json

run_dir=runs/main-job
echo "== EDAC (N = 10, eta = 0: the paper's settings for halfcheetah-random) on the dataset: ${updates} updates"
build/edac train --preset edac/halfcheetah-random --dataset "${dataset}" \
  --num_updates_on_epoch 1000 --num_epochs "${epochs}" --eval_every 2 --eval_episodes 10 \
  --run_dir "${run_dir}" --overwrite --progress lines

echo "== the trained policy, 10 fresh episodes"
build/edac eval "${run_dir}" --episodes 10 --seed 7 --json > /tmp/edac-main-job-eval.json

echo "== the result"
/usr/bin/python3 - "${run_dir}" <<'PYTHON'
import json, sys
run_dir = sys.argv[1]
load = lambda name: json.load(open("/tmp/edac-main-job-" + name + ".json"))
random_policy, dataset, trained = load("random"), load("dataset"), load("eval")
rows = [json.loads(line) for line in open(run_dir + "/metrics.jsonl") if line.strip()]
curve = [(r["updates"], r["normalized_score"]) for r in rows if "normalized_score" in r]
print("normalised score (D4RL: 0 = random actions, 100 = expert)")
print("  random policy        %6.1f   (10 episodes)" % random_policy["normalized_score"])
print("  the dataset itself   %6.1f   (%d episodes of uniform random actions)" % (dataset["normalized_score"], dataset["episodes"]))
print("  EDAC, trained        %6.1f ± %.1f   (10 fresh episodes after %d updates; best evaluation %.1f)" % (
    trained["normalized_score"], trained["std_normalized_score"], rows[-1]["updates"], max(s for _, s in curve)))
print("  the paper's EDAC     %6.1f   (after 3 000 000 updates on D4RL's 1M-row file)" % 28.4)
print("learning curve (normalised score at each evaluation):")
top = max(max(s for _, s in curve), 1.0)
for updates, score in curve:
    print("  %7d updates %6.1f  %s" % (updates, score, "#" * max(0, int(round(40 * score / top)))))
PYTHON
build/edac plot "${run_dir}" --out "${run_dir}/learning_curve.svg"
echo "run directory: ${run_dir} (metrics.csv, metrics.jsonl, the figure learning_curve.svg)"
echo "to watch runs live: build/edac dashboard --runs runs   (then open http://127.0.0.1:8787/)"
echo "the full run: build/edac train --preset edac/halfcheetah-random (3 000 000 updates; --num_epochs N shortens it)"
