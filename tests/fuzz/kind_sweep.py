"""Sweep files read by `edac sweep FILE --dry-run`: the shipped sweeps/*.yaml and a small one
with every section, mutated like configs (values, keys, lines, YAML snippets, bytes). A dry run
must end in a listing or a clean error, and never write its sweep directory."""
import glob
import os

import harness
from kind_text import YamlKind

SMALL_SWEEP = """name: fuzz
preset: edac/halfcheetah-medium
base:
  num_epochs: 3
  num_updates_on_epoch: 10
grid:
  num_critics: [2, 5]
  train_seed: [0, 1]
runs:
  - {temperature: learned}
  - {temperature: fixed, alpha: 0.1}
resources:
  cpus_per_run: 1
  mem: 2G
  time: "1-00:00:00"
  sbatch: ["--constraint=x"]
"""


class SweepKind(YamlKind):
    name = "sweep"
    file_name = "sweep.yaml"

    def prepare(self):
        for path in sorted(glob.glob(os.path.join(self.repo, "sweeps", "*.yaml"))):
            with open(path, "rb") as f:
                self.seeds.append(f.read())
        self.seeds.append(SMALL_SWEEP.encode())

    def run_file(self, path):
        target = os.path.join(os.path.dirname(path), "sweep-dir")
        outcome, rc, output = harness.run([self.edac, "sweep", path, "--dry-run", "--dir", target], self.timeout)
        if os.path.exists(target):
            return harness.Outcome.CRASH, "--dry-run wrote " + target
        return outcome, output.strip().splitlines()[-1] if output.strip() and outcome != "accepted" else ""
