// The minimum-of-N-critics figure's second panel, from a real checkpoint (/api/critics): every
// critic's Q along one action dimension at a dataset state, their minimum, the mean − kσ with
// Elfving's k for this N, and the dataset's action marked.
import * as Inputs from "@observablehq/inputs";
import * as Plot from "@observablehq/plot";
import {whenCheckpointRunsChange} from "./checkpoint_runs.js";
import {elfvingShift} from "./min_critics_figure.js";

function panelFigure(data) {
  const k = elfvingShift(data.critics);
  const lines = data.points.flatMap((p) => p.q.map((q, critic) => ({critic, action: p.action, q})));
  const rows = data.points.map((p) => ({...p, lower: p.mean - k * p.std}));
  const atData = rows.filter((p) => p.action === data.dataset_action);
  return Plot.plot({
    document,
    width: 640,
    height: 320,
    style: {fontFamily: "sans-serif", fontSize: "11px", background: "white"},
    x: {label: `action dimension ${data.dim} (the others at the dataset's action)`, domain: [-1, 1]},
    y: {label: "Q(s, a)", grid: true},
    marks: [
      Plot.lineY(lines, {x: "action", y: "q", z: "critic", stroke: "#7aa6d6", strokeWidth: 1}),
      Plot.lineY(rows, {x: "action", y: "min", stroke: "#d62728", strokeWidth: 2.2}),
      Plot.lineY(rows, {x: "action", y: "lower", stroke: "#d62728", strokeDasharray: "6,4", strokeWidth: 1.5}),
      Plot.ruleX([data.dataset_action], {stroke: "#444", strokeDasharray: "2,3"}),
      Plot.dot(atData, {x: "action", y: "min", r: 4, fill: "#d62728"}),
      Plot.text([data.dataset_action], {x: (d) => d, frameAnchor: "top", dy: 4, text: () => "dataset action", fill: "#444"}),
      Plot.text([`${data.critics} critics; red: their minimum; dashed: mean − ${k.toFixed(2)}σ (Elfving's k for N = ${data.critics})`],
        {frameAnchor: "top-right", dx: -4, dy: 14, text: (d) => d, fill: "#d62728", textAnchor: "end"}),
    ],
  });
}

export function startCriticsPanel(getRuns) {
  const controls = document.getElementById("critics-panel-controls");
  const target = document.getElementById("critics-panel");
  return whenCheckpointRunsChange(getRuns, controls, (runs) => {
    const run = Inputs.select(runs, {label: "run", format: (r) => r.id});
    run.id = "critics-run";
    const row = Inputs.number({label: "dataset row", value: 0, step: 1, min: 0});
    row.id = "critics-row";
    const dim = Inputs.number({label: "action dimension", value: 0, step: 1, min: 0});
    dim.id = "critics-dim";
    const go = Inputs.button([["draw", async () => {
      const query = new URLSearchParams({run: run.value.id, row: String(row.value), dim: String(dim.value)});
      target.textContent = "Reading the dataset and the checkpoint…";
      const response = await fetch(`/api/critics?${query}`, {cache: "no-store"});
      const body = await response.json();
      if (!response.ok) {
        target.textContent = body.error;
        return;
      }
      const figure = panelFigure(body);
      figure.id = "critics-panel-figure";
      target.replaceChildren(figure);
    }]]);
    go.id = "critics-go";
    controls.replaceChildren(run, row, dim, go);
  });
}
