// The pose figure: a robot in side view as MuJoCo places it (the server's /api/pose or a
// rollout frame: capsules with their real radii, joint anchors), in the explainer's style:
// ground line, limbs as round-capped strokes, joints as white markers. Walker2d's left leg,
// which the side view puts exactly behind its right one, is drawn lighter.
import * as Plot from "@observablehq/plot";

// The window of the view (metres), wide enough for the longest robot and the hopper's height.
const SPAN_X = 2.6, SPAN_Z = 1.7;

export function poseFigure(view, {document, width = 640, centerX} = {}) {
  const margin = 30;
  const inner = width - 2 * margin;
  const height = Math.round((inner * SPAN_Z) / SPAN_X) + 2 * margin;
  const pxPerMetre = inner / SPAN_X;
  const xs = view.geoms.flatMap((g) => [g.from[0], g.to[0]]);
  const cx = centerX ?? (Math.min(...xs) + Math.max(...xs)) / 2;
  const x = (p) => p[0], z = (p) => p[1];
  return Plot.plot({
    document,
    width,
    height,
    margin,
    style: {fontFamily: "sans-serif", fontSize: "10px", background: "white"},
    x: {domain: [cx - SPAN_X / 2, cx + SPAN_X / 2], label: "x (m)"},
    y: {domain: [-0.1, SPAN_Z - 0.1], label: "z (m)"},
    marks: [
      Plot.ruleY([0], {stroke: "#6b8e5a", strokeWidth: 2}),
      Plot.link(view.geoms.slice().sort((a, b) => /left/.test(b.body) - /left/.test(a.body)), {
        x1: (g) => x(g.from), y1: (g) => z(g.from), x2: (g) => x(g.to), y2: (g) => z(g.to),
        stroke: (g) => (/left/.test(g.body) ? "#dcb996" : "#b07a4a"), strokeLinecap: "round", strokeWidth: (g) => Math.max(1, 2 * g.radius * pxPerMetre),
        title: (g) => `${g.name || g.body}`,
      }),
      Plot.dot(view.joints, {
        x: (j) => x(j.anchor), y: (j) => z(j.anchor), r: 3.5, fill: "white", stroke: "#222", strokeWidth: 1.2,
        title: (j) => `${j.name} ${j.anchor[0].toFixed(4)} ${j.anchor[1].toFixed(4)}`,
      }),
    ],
  });
}
