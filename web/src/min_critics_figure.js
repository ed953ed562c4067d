// The minimum-of-N-critics figure of the EDAC explainer: N critics, each the true Q-curve plus
// its own smooth Gaussian error of standard deviation σ(a) (small near the dataset's action,
// growing away from it), their pointwise minimum, and Elfving's approximation of the expected
// minimum of N normal draws, E[min] ≈ m − Φ⁻¹((N − π/8)/(N − π/4 + 1))·σ. The critics come
// from a seeded stream, and critic i is the same for every N, so adding critics can only lower
// the minimum.
import * as Plot from "@observablehq/plot";

const A_DATA = 0.3;  // the dataset's action on this illustrative dimension
const trueQ = (a) => 1.5 - 2 * (a - A_DATA) ** 2;
const sigma = (a) => 0.08 + 0.5 * Math.abs(a - A_DATA);

// mulberry32: a small seeded generator, so every page shows the same critics.
function generator(seed) {
  let s = seed >>> 0;
  return () => {
    s = (s + 0x6d2b79f5) >>> 0;
    let t = s;
    t = Math.imul(t ^ (t >>> 15), t | 1);
    t ^= t + Math.imul(t ^ (t >>> 7), t | 61);
    return ((t ^ (t >>> 14)) >>> 0) / 4294967296;
  };
}

function normals(uniform, count) {  // Box–Muller
  const out = [];
  while (out.length < count) {
    const u = Math.max(uniform(), 1e-12), v = uniform();
    const r = Math.sqrt(-2 * Math.log(u));
    out.push(r * Math.cos(2 * Math.PI * v), r * Math.sin(2 * Math.PI * v));
  }
  return out.slice(0, count);
}

// Φ, through erf (Abramowitz and Stegun 7.1.26, error below 1.5e-7), and its inverse by bisection.
function normalCdf(x) {
  const t = 1 / (1 + 0.3275911 * (Math.abs(x) / Math.SQRT2));
  const poly = t * (0.254829592 + t * (-0.284496736 + t * (1.421413741 + t * (-1.453152027 + t * 1.061405429))));
  const erf = 1 - poly * Math.exp(-(x * x) / 2);
  return x >= 0 ? (1 + erf) / 2 : (1 - erf) / 2;
}
export function normalQuantile(p) {
  let lo = -10, hi = 10;
  for (let i = 0; i < 80; ++i) {
    const mid = (lo + hi) / 2;
    if (normalCdf(mid) < p) lo = mid;
    else hi = mid;
  }
  return (lo + hi) / 2;
}

// How many σ below the mean the minimum of N normal draws falls on average (Elfving).
export function elfvingShift(n) {
  return normalQuantile((n - Math.PI / 8) / (n - Math.PI / 4 + 1));
}

// The curves for N critics: {actions, critics: [{critic, a, q}], rows: [{a, q, lo, hi, min, predicted}], gap, predictedGap}
// gap: the mean over actions of (min − Q)/σ; predictedGap: −elfvingShift(N).
export function minCriticsData(n, seed = 1) {
  const uniform = generator(seed);
  // Critic i's error: σ(a)·(g1 cos(ωa) + g2 sin(ωa)) with g1, g2 standard normal is a normal
  // of variance σ(a)² at every a, smooth in a.
  const draws = normals(uniform, 3 * 64);
  const actions = Array.from({length: 121}, (_, k) => -1 + k / 60);
  const critics = [];
  const rows = actions.map((a) => ({a, q: trueQ(a), lo: trueQ(a) - sigma(a), hi: trueQ(a) + sigma(a), min: Infinity}));
  for (let i = 0; i < n; ++i) {
    const [g1, g2, w] = draws.slice(3 * i, 3 * i + 3);
    const omega = 2 + 1.5 * Math.abs(w);
    actions.forEach((a, k) => {
      const q = trueQ(a) + sigma(a) * (g1 * Math.cos(omega * a) + g2 * Math.sin(omega * a));
      critics.push({critic: i, a, q});
      rows[k].min = Math.min(rows[k].min, q);
    });
  }
  const shift = elfvingShift(n);
  for (const r of rows) r.predicted = r.q - shift * sigma(r.a);
  const gap = rows.reduce((s, r) => s + (r.min - r.q) / sigma(r.a), 0) / rows.length;
  return {critics, rows, gap, predictedGap: -shift};
}

export function minCriticsFigure(n, {document, width = 640, seed = 1} = {}) {
  const {critics, rows} = minCriticsData(n, seed);
  return Plot.plot({
    document,
    width,
    height: 360,
    style: {fontFamily: "sans-serif", fontSize: "11px", background: "white"},
    x: {label: "action a (one dimension)", domain: [-1, 1]},
    y: {label: "Q(s, a)", domain: [-3.5, 2.5], clamp: true},
    marks: [
      Plot.areaY(rows, {x: "a", y1: "lo", y2: "hi", fill: "#999", fillOpacity: 0.2}),
      Plot.lineY(critics, {x: "a", y: "q", z: "critic", stroke: "#7aa6d6", strokeWidth: 0.8, strokeOpacity: 0.7}),
      Plot.lineY(rows, {x: "a", y: "q", stroke: "black", strokeWidth: 2}),
      Plot.lineY(rows, {x: "a", y: "min", stroke: "#d62728", strokeWidth: 2.2}),
      Plot.lineY(rows, {x: "a", y: "predicted", stroke: "#d62728", strokeDasharray: "6,4", strokeWidth: 1.5}),
      Plot.ruleX([A_DATA], {stroke: "#444", strokeDasharray: "2,3"}),
      Plot.text([A_DATA], {x: (d) => d, frameAnchor: "top", dy: 4, text: () => "dataset action", fill: "#444"}),
      Plot.text(
        [
          {t: "true Q ± σ", color: "black"},
          {t: `min of ${n} critics`, color: "#d62728"},
          {t: "Elfving: m − Φ⁻¹((N − π/8)/(N − π/4 + 1))·σ (dashed)", color: "#d62728"},
        ],
        {x: 0.98, y: (d, i) => -2.3 - 0.35 * i, text: "t", fill: "color", textAnchor: "end"}
      ),
    ],
  });
}
