// The dashboard page: the runs table (sortable, filterable, rows checked for the curves) and the
// learning curves of any logged metric, grouped by any config key, both refreshed every
// POLL_MS from the server's JSON API (src/dashboard/api.h).
import * as Inputs from "@observablehq/inputs";
import {curveFigure} from "./curve_figure.js";
import {startMinCriticsFigure, startPoseFigure} from "./explainers.js";
import {startRolloutViewer} from "./rollout_viewer.js";
import {startCriticsPanel} from "./critics_panel.js";
import {startReportPage} from "./report_page.js";
import {element, getJSON} from "./page_helpers.js";

const POLL_MS = 2000;

const COLUMNS = [
  {key: "id", label: "run"},
  {key: "env_name", label: "env"},
  {key: "dataset", label: "dataset", text: (r) => (r.dataset || "").split("/").pop()},  // the file's name; its path on hover
  {key: "algorithm", label: "algorithm"},
  {key: "num_critics", label: "N", num: true},
  {key: "eta", label: "η", num: true},
  {key: "batch_size", label: "batch", num: true},
  {key: "reduction", label: "reduction"},
  {key: "train_seed", label: "seed", num: true},
  {key: "state", label: "status"},
  {key: "progress", label: "updates", num: true, value: (r) => r.updates_done, text: (r) => `${r.updates_done} / ${r.updates_planned}`},
  {key: "eta_s", label: "ETA", num: true, text: (r) => duration(r.eta_s)},
  {key: "last_score", label: "score", num: true, text: (r) => fixed(r.last_score, 1)},
  {key: "best_score", label: "best", num: true, text: (r) => fixed(r.best_score, 1)},
  {key: "updates_per_s", label: "updates/s", num: true, text: (r) => fixed(r.updates_per_s, 1)},
];

const state = {runs: [], metrics: [], groupKeys: [], checked: new Set(), sort: {key: "id", dir: 1}, filter: "", metric: "", groupBy: ""};

function fixed(v, digits) {
  return v == null ? "" : v.toFixed(digits);
}

function duration(s) {
  if (s == null) return "";
  const h = Math.floor(s / 3600), m = Math.floor((s % 3600) / 60), sec = Math.floor(s % 60);
  return h > 0 ? `${h}h ${String(m).padStart(2, "0")}m` : `${m}m ${String(sec).padStart(2, "0")}s`;
}

function cellValue(run, column) {
  if (column.value) return column.value(run);
  const v = run[column.key];
  if (column.num && v !== "" && v != null && !Number.isNaN(Number(v))) return Number(v);
  return v ?? "";
}

function visibleRuns() {
  const words = state.filter.toLowerCase().split(/\s+/).filter(Boolean);
  const rows = state.runs.filter((run) => {
    const text = COLUMNS.map((c) => String(run[c.key] ?? "")).join(" ").toLowerCase() + " " + (run.reason || "").toLowerCase();
    return words.every((w) => text.includes(w));
  });
  const column = COLUMNS.find((c) => c.key === state.sort.key) ?? COLUMNS[0];
  return rows.sort((a, b) => {
    const x = cellValue(a, column), y = cellValue(b, column);
    if (x === y) return 0;
    if (x === "" || x == null) return 1;  // empty cells last either way
    if (y === "" || y == null) return -1;
    return (x < y ? -1 : 1) * state.sort.dir;
  });
}

function renderTable() {
  const rows = visibleRuns();
  const head = element("tr", {}, [
    element("th", {text: "✓", title: "Check runs to draw only them"}),
    ...COLUMNS.map((c) =>
      element("th", {
        text: c.label,
        class: state.sort.key === c.key ? (state.sort.dir > 0 ? "sorted-asc" : "sorted-desc") : "",
        "data-key": c.key,
        onclick: () => {
          state.sort = {key: c.key, dir: state.sort.key === c.key ? -state.sort.dir : 1};
          renderTable();
        },
      })
    ),
  ]);
  const body = rows.map((run) => {
    const box = element("input", {type: "checkbox", onchange: (event) => {
      if (event.target.checked) state.checked.add(run.id);
      else state.checked.delete(run.id);
      refreshCurves();
    }});
    box.checked = state.checked.has(run.id);
    return element("tr", {"data-run": run.id}, [
      element("td", {}, [box]),
      ...COLUMNS.map((c) => {
        let text = c.text ? c.text(run) : String(run[c.key] ?? "");
        if (c.key === "state" && run.reason) text += `: ${run.reason}`;
        const cls = [c.num ? "num" : "", c.key === "state" ? `state state-${run.state}` : ""].join(" ").trim();
        const attributes = cls ? {text, class: cls} : {text};
        if (c.key === "dataset" && run.dataset) attributes.title = run.dataset;
        return element("td", attributes);
      }),
    ]);
  });
  const table = element("table", {class: "runs"}, [element("thead", {}, [head]), element("tbody", {}, body)]);
  const count = element("p", {class: "note", text: `${rows.length} of ${state.runs.length} runs`});
  document.getElementById("runs-table").replaceChildren(table, count);
}

const updateRolloutViewer = startRolloutViewer(() => state.runs);
const updateCriticsPanel = startCriticsPanel(() => state.runs);
const updateReportPage = startReportPage();

let controlsKey = "";
function renderControls() {
  // Rebuilt only when the names change, so an open menu is not closed by a refresh.
  const key = JSON.stringify([state.metrics, state.groupKeys]);
  if (key === controlsKey) return;
  controlsKey = key;
  if (!state.metrics.includes(state.metric))
    state.metric = state.metrics.includes("normalized_score") ? "normalized_score" : state.metrics[0] ?? "";
  const metric = Inputs.select(state.metrics, {label: "metric", value: state.metric});
  metric.id = "metric";
  metric.addEventListener("input", () => {
    state.metric = metric.value;
    refreshCurves();
  });
  const group = Inputs.select(["", ...state.groupKeys], {label: "group by", value: state.groupBy, format: (k) => k || "(each run its own line)"});
  group.id = "group-by";
  group.addEventListener("input", () => {
    state.groupBy = group.value;
    refreshCurves();
  });
  document.getElementById("curve-controls").replaceChildren(metric, group);
}

// One request at a time; a change made while one is out (a metric picked, a run checked) is
// drawn as soon as it returns, not at the next poll. The figure is rebuilt only when its data
// changed, so a tooltip being read is not swept away every POLL_MS.
let curvesBusy = false, curvesAgain = false, drawnCurves = "";
async function refreshCurves() {
  const target = document.getElementById("curves");
  if (curvesBusy) {
    curvesAgain = true;
    return;
  }
  if (!state.metric) {
    target.replaceChildren(element("p", {class: "note", text: "No run has logged a metric yet."}));
    drawnCurves = "";
    return;
  }
  const ids = state.checked.size > 0 ? [...state.checked] : visibleRuns().map((r) => r.id);
  if (ids.length === 0) {  // the filter leaves no run: nothing to draw (no ids would mean every run)
    target.replaceChildren(element("p", {class: "note", text: "No run matches the filter."}));
    drawnCurves = "";
    return;
  }
  curvesBusy = true;
  try {
    // POST: the ids of a large sweep do not fit in a URL.
    const data = await getJSON("/api/curves", {metric: state.metric, group_by: state.groupBy, runs: ids});
    const width = Math.max(480, target.clientWidth || 760);
    const key = JSON.stringify([data, width]);
    if (key !== drawnCurves) {
      const figure = curveFigure(data, {document, width});
      figure.id = "curve-figure";
      target.replaceChildren(figure);
      drawnCurves = key;
    }
  } catch (error) {
    target.replaceChildren(element("p", {class: "error", text: String(error.message)}));
    drawnCurves = "";
  } finally {
    curvesBusy = false;
  }
  if (curvesAgain) {
    curvesAgain = false;
    await refreshCurves();
  }
}

async function refresh() {
  try {
    const data = await getJSON("/api/runs");
    state.runs = data.runs;
    state.metrics = data.metrics;
    state.groupKeys = data.group_keys;
    for (const id of [...state.checked]) if (!state.runs.some((r) => r.id === id)) state.checked.delete(id);
    document.getElementById("root").textContent = `runs under ${data.root}`;
    document.getElementById("updated").textContent = `updated ${new Date().toLocaleTimeString()}`;
    renderTable();
    renderControls();
    updateRolloutViewer();
    updateCriticsPanel();
    await refreshCurves();
    await updateReportPage();
  } catch (error) {
    document.getElementById("updated").textContent = `cannot reach the server: ${error.message}`;
  }
  setTimeout(refresh, POLL_MS);
}

function start() {
  const filter = Inputs.text({label: "filter", placeholder: "words in any column, e.g. hopper running"});
  filter.id = "filter";
  filter.addEventListener("input", () => {
    state.filter = filter.value;
    renderTable();
    refreshCurves();
  });
  document.getElementById("table-controls").replaceChildren(filter);
  refresh();
  startPoseFigure();
  startMinCriticsFigure();
}

start();
