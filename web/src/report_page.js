// The report page: the sweep and report folders under the runs root (/api/sweeps) and, for a
// chosen report, edac report's paper-style tables (ours, mean ± std over seeds with the seeds
// and updates behind each cell, beside the paper's and CORL's published numbers) and each task's
// learning curves drawn by the same figure code as the dashboard's curves and edac plot.
import * as Inputs from "@observablehq/inputs";
import {curveFigure} from "./curve_figure.js";

function element(tag, attributes = {}, children = []) {
  const e = document.createElement(tag);
  for (const [k, v] of Object.entries(attributes)) {
    if (k === "text") e.textContent = v;
    else e.setAttribute(k, v);
  }
  for (const c of children) e.append(c);
  return e;
}

async function getJSON(url) {
  const response = await fetch(url, {cache: "no-store"});
  const body = await response.json();
  if (!response.ok) throw new Error(body.error || `${response.status}`);
  return body;
}

const fixed = (v) => (v == null ? "–" : v.toFixed(1));
const plusMinus = (s) => (s == null || s.mean == null ? "–" : s.std == null ? fixed(s.mean) : `${fixed(s.mean)} ± ${fixed(s.std)}`);

// 500000 -> "500k", 3000000 -> "3M", as edac report writes them.
function shortCount(n) {
  if (n >= 1e6 && n % 1e6 === 0) return `${n / 1e6}M`;
  if (n >= 1e3 && n % 1e3 === 0) return `${n / 1e3}k`;
  return String(n);
}

function cellText(stat, cell) {
  let updates = shortCount(cell.min_updates);
  if (cell.max_updates !== cell.min_updates) updates += `–${shortCount(cell.max_updates)}`;
  return `${plusMinus(stat)} (${stat.n} ${stat.n === 1 ? "seed" : "seeds"}, ${updates})`;
}

// Numbers sort as numbers ("2" before "10"), as in edac report's columns.
function byValue(a, b) {
  const x = Number(a), y = Number(b);
  if (a !== "" && b !== "" && !Number.isNaN(x) && !Number.isNaN(y)) return x - y;
  return a < b ? -1 : a > b ? 1 : 0;
}

const SOURCE_NAMES = {paper: "paper", corl_last: "CORL last", corl_best: "CORL best"};

// One of edac report's tables: a row per task, a column per group, the published numbers beside
// each algorithm's column when the groups are algorithms, else once at the end for the runs'
// one algorithm.
function reportTable(report, title, field, sources) {
  const groupBy = report.group_by;
  const byAlgorithm = groupBy === "algorithm";
  const cells = new Map(report.cells.map((c) => [`${c.task}\u0000${c.group}`, c]));
  const tasks = [...new Set(report.cells.map((c) => c.task))].sort();
  const groups = [...new Set(report.cells.map((c) => c.group))].sort(byValue);
  const algorithms = [...new Set(report.cells.map((c) => c.published_algorithm).filter(Boolean))];
  const single = !byAlgorithm && algorithms.length === 1 ? algorithms[0] : "";
  const header = ["task"];
  for (const g of groups) {
    header.push(byAlgorithm ? g : `${groupBy} ${g}`);
    if (byAlgorithm) for (const s of sources) header.push(`${g} (${SOURCE_NAMES[s]})`);
  }
  if (single) for (const s of sources) header.push(`${single} (${SOURCE_NAMES[s]})`);
  const rows = tasks.map((task) => {
    const row = [task];
    const published = (cell) => {
      for (const s of sources) row.push(cell ? plusMinus(cell.published[s]) : "–");
    };
    for (const g of groups) {
      const cell = cells.get(`${task}\u0000${g}`);
      row.push(cell ? cellText(cell[field], cell) : "–");
      if (byAlgorithm) published(cell);
    }
    if (single) published(report.cells.find((c) => c.task === task && c.published_algorithm === single));
    return row;
  });
  const table = element("table", {class: "report-table", "data-table": field}, [
    element("thead", {}, [element("tr", {}, header.map((h) => element("th", {text: h})))]),
    element("tbody", {}, rows.map((r) => element("tr", {"data-task": r[0]}, r.map((c, i) => element("td", {text: c, class: i > 0 ? "num" : ""}))))),
  ]);
  return [element("h3", {text: title}), table];
}

function showReport(target, view) {
  const r = view.report;
  const parts = [
    element("p", {class: "note", text: `edac report of ${(r.inputs || []).join(", ")}; columns: ${r.group_by}. ` +
      "Normalised score, mean ± std over seeds (seeds, updates); published numbers from data/published-scores.json " +
      "(the paper: 3M updates; CORL: 3M for SAC-N / EDAC, 1M for CQL / BC)."}),
    ...reportTable(r, "Last: the final evaluation", "last", ["paper", "corl_last"]),
    ...reportTable(r, "Best: each seed's best evaluation", "best", ["corl_best"]),
    ...reportTable(r, `Mean of the last ${r.last_k} evaluations`, "last_k", []),
  ];
  view.figures.forEach((f, i) => {
    parts.push(element("h3", {text: `Learning curves: ${f.task}`}));
    const figure = curveFigure(f.data, {document, width: Math.max(480, target.clientWidth || 760)});
    figure.classList.add("report-figure");
    figure.dataset.task = f.task;
    figure.id = `report-figure-${i}`;
    parts.push(figure);
  });
  const notes = [...(r.notes || []), ...view.notes];
  if (notes.length > 0) parts.push(element("h3", {text: "Notes"}), element("ul", {class: "note"}, notes.map((n) => element("li", {text: n}))));
  target.replaceChildren(...parts);
}

function showSweep(target, sweep, open) {
  const states = Object.entries(sweep.states).map(([s, n]) => `${n} ${s}`).join(", ");
  const parts = [element("p", {class: "note", text: `sweep ${sweep.id}: ${sweep.runs} runs${states ? ` (${states})` : ""}.`})];
  const others = sweep.reports.filter((id) => id !== sweep.id);
  if (others.length > 0) {
    parts.push(element("p", {class: "note", text: "Its reports:"}));
    for (const id of others) {
      const button = element("button", {type: "button", "data-report": id, text: id});
      button.addEventListener("click", () => open(id));
      parts.push(button);
    }
  } else {
    parts.push(element("p", {class: "note", text: `No report yet: edac report ${sweep.id} --out ${sweep.id}/report (under the runs folder) makes one.`}));
  }
  target.replaceChildren(...parts);
}

export function startReportPage() {
  const controls = document.getElementById("report-controls");
  const target = document.getElementById("report");
  let sweeps = [], listed = "", chosen = "", choice = null, fetchedAt = -Infinity;

  async function show(id) {
    chosen = id;
    const sweep = sweeps.find((s) => s.id === id);
    if (!sweep) return;
    try {
      if (sweep.report) showReport(target, await getJSON(`/api/report?${new URLSearchParams({id})}`));
      else showSweep(target, sweep, open);
    } catch (error) {
      target.replaceChildren(element("p", {class: "error", text: String(error.message)}));
    }
  }
  function open(id) {
    if (choice) choice.value = id;
    show(id);
  }

  // Called on every refresh of the page; the folders change seldom, so they are listed again
  // only every LIST_MS, which keeps the polling of a large runs folder cheap.
  const LIST_MS = 10000;
  return async function update() {
    if (Date.now() - fetchedAt < LIST_MS) return;
    fetchedAt = Date.now();
    let data;
    try {
      data = await getJSON("/api/sweeps");
    } catch (error) {
      target.replaceChildren(element("p", {class: "error", text: String(error.message)}));
      return;
    }
    const key = JSON.stringify(data.sweeps);
    if (key === listed) return;  // rebuilt only when the folders change, so an open menu stays open
    listed = key;
    sweeps = data.sweeps;
    if (sweeps.length === 0) {
      controls.replaceChildren();
      target.replaceChildren(element("p", {class: "note", text: "No sweep (manifest.json) or report (report.json) under the runs folder."}));
      return;
    }
    if (!sweeps.some((s) => s.id === chosen)) chosen = (sweeps.find((s) => s.report) ?? sweeps[0]).id;
    const label = (s) => `${s.id}${s.report ? " (report)" : ""}${s.manifest ? ` (sweep, ${s.runs} runs)` : ""}`;
    const select = Inputs.select(sweeps.map((s) => s.id), {label: "sweep or report", value: chosen, format: (id) => label(sweeps.find((s) => s.id === id))});
    select.id = "report-choice";
    select.addEventListener("input", () => show(select.value));
    choice = select;
    controls.replaceChildren(select);
    await show(chosen);
  };
}
