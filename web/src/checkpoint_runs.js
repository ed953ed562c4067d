// The run picker that the critics panel and the rollout viewer share: both act on a run's
// checkpoints, so each rebuilds its controls only when the runs that have checkpoints, or
// their checkpoints, change (the page polls /api/runs; rebuilding on every poll would reset
// what the user picked).
export function whenCheckpointRunsChange(getRuns, controls, build) {
  let built = "";
  return function update() {
    const runs = getRuns().filter((r) => r.checkpoints && r.checkpoints.length > 0);
    const key = JSON.stringify(runs.map((r) => [r.id, r.checkpoints]));
    if (key === built) return;
    built = key;
    if (runs.length === 0) {
      controls.replaceChildren(Object.assign(document.createElement("p"), {className: "note", textContent: "No run has a checkpoint yet."}));
      return;
    }
    build(runs);
  };
}
