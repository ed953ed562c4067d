// The report page: the sweep and report folders under the runs root (/api/sweeps) and, for a
// chosen report, edac report's paper-style tables (ours, mean ± std over seeds with the seeds
// and updates behind each cell, beside the paper's and CORL's published numbers) and each task's
// learning curves drawn by the same figure code as the dashboard's curves and edac plot.
import * as Inputs from "@observablehq/inputs";
import {curveFigure} from "./curve_figure.js";
import {element, getJSON} from "./page_helpers.js";

// One of edac report's tables as report.json holds it (the very rows of report.md): a row per
// task, a column per group, the published numbers beside them.
function reportTable(table) {
  const tableElement = element("table", {class: "report-table", "data-table": table.id}, [
    element("thead", {}, [element("tr", {}, table.header.map((h) => element("th", {text: h})))]),
    element("tbody", {}, table.rows.map((r) => element("tr", {"data-task": r[0]}, r.map((c, i) => element("td", {text: c, class: i > 0 ? "num" : ""}))))),
  ]);
  return [element("h3", {text: table.title}), element("p", {class: "note", text: table.note}), tableElement];
}

function showReport(target, view) {
  const r = view.report;
  const parts = [
    element("p", {class: "note", text: `edac report of ${(r.inputs || []).join(", ")}; columns: ${r.group_by}. ` +
      "Published numbers from data/published-scores.json (the paper: 3M updates; CORL: 3M for SAC-N / EDAC, 1M for CQL / BC)."}),
  ];
  if (Array.isArray(r.tables)) for (const t of r.tables) parts.push(...reportTable(t));
  else parts.push(element("p", {class: "error", text: "This report.json has no tables: an older edac wrote it; run edac report again."}));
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
