// The learning-curve figure: one line per group (its mean over the group's runs at each update,
// a dot at each point, or for a dense group a tip at the pointer) inside a band of ± one standard deviation, each line labelled at its end.
// The same code draws the dashboard's curves in the page and `edac plot`'s files in Node.
//
// Input, the curve data of docs/dashboard.md:
//   {metric, group_by, groups: [{name, runs, points: [{update, mean, std, n}]}],
//    references?: [{label, value}]}   (dashed horizontal lines, e.g. a published score, each
//                                      with its label; labels closer than their height are stacked)
import * as Plot from "@observablehq/plot";

// A group with more points than this gets no dot per point (3000 epochs × 20 runs would be
// 60 000 elements, rebuilt on every poll): its values show in a tip at the pointer instead.
export const MAX_DOTTED_POINTS = 300;

export function curveFigure(data, {document, width = 760, height = 420} = {}) {
  const rows = [];
  for (const group of data.groups)
    for (const p of group.points)
      rows.push({group: group.name, update: p.update, mean: p.mean, lo: p.mean - p.std, hi: p.mean + p.std, n: p.n});
  const dense = new Set(data.groups.filter((g) => g.points.length > MAX_DOTTED_POINTS).map((g) => g.name));
  const dotted = rows.filter((r) => !dense.has(r.group));
  const tipped = rows.filter((r) => dense.has(r.group));
  const describe = (d) => `${d.group}\nupdate ${d.update}\n${d.mean.toFixed(3)} ± ${(d.hi - d.mean).toFixed(3)} (n = ${d.n})`;
  const names = data.groups.map((g) => g.name);
  const references = data.references ?? [];
  // Room on the right for the end labels, up to a limit (long run paths are cut by the edge).
  const longest = Math.max(0, ...names.map((n) => n.length));
  const marginRight = Math.min(280, 16 + 6.5 * longest);
  return Plot.plot({
    document,
    width,
    height,
    marginRight,
    marginLeft: 56,
    style: {fontFamily: "sans-serif", fontSize: "11px", background: "white"},
    x: {label: "updates", grid: true, tickFormat: "s"},
    y: {label: data.metric, grid: true},
    color: {type: "categorical", domain: names, scheme: "tableau10"},
    marks: [
      Plot.areaY(rows, {x: "update", y1: "lo", y2: "hi", z: "group", fill: "group", fillOpacity: 0.18}),
      Plot.lineY(rows, {x: "update", y: "mean", z: "group", stroke: "group", strokeWidth: 1.6}),
      Plot.dot(dotted, {x: "update", y: "mean", fill: "group", r: 2.2, title: describe}),
      ...(tipped.length > 0 ? [Plot.tip(tipped, Plot.pointer({x: "update", y: "mean", title: describe}))] : []),
      Plot.text(rows, Plot.selectLast({x: "update", y: "mean", z: "group", text: "group", fill: "group", dx: 5, textAnchor: "start"})),
      Plot.ruleY(references, {y: "value", stroke: "#555", strokeDasharray: "5,4", render: labelled("reference")}),
      Plot.text(references, {y: "value", text: "label", frameAnchor: "left", dy: -6, dx: 4, fill: "#555", textAnchor: "start",
        render: stackedLabels}),
    ],
  });
}

// The height a reference label takes (11 px text with a little air), in pixels.
export const LABEL_HEIGHT = 13;

// A render transform naming the mark's group, so that the figure's own labels (aria-label
// "text") and the reference lines' can be told apart.
function labelled(name) {
  return (index, scales, values, dimensions, context, next) => {
    const g = next(index, scales, values, dimensions, context);
    g.setAttribute("aria-label", name);
    return g;
  };
}

// Reference labels whose lines lie closer than a label's height would be drawn over each
// other: from the top down, each label goes at least LABEL_HEIGHT below the one above it
// (ties in the order the references come), and if that pushes the lowest past the bottom of
// the frame, the stack is pushed back up from there. The same data always gives the same figure.
function stackedLabels(index, scales, values, dimensions, context, next) {
  const y = Float64Array.from(values.y);
  const order = [...index].sort((a, b) => y[a] - y[b] || a - b);
  for (let k = 1; k < order.length; ++k) y[order[k]] = Math.max(y[order[k]], y[order[k - 1]] + LABEL_HEIGHT);
  const bottom = dimensions.height - dimensions.marginBottom;
  if (order.length > 0) y[order[order.length - 1]] = Math.min(y[order[order.length - 1]], bottom);
  for (let k = order.length - 1; k > 0; --k) y[order[k - 1]] = Math.min(y[order[k - 1]], y[order[k]] - LABEL_HEIGHT);
  return labelled("reference label")(index, scales, {...values, y}, dimensions, context, next);
}
