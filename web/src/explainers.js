// The explainer's two interactive figures on the page: the pose figure (sliders for the joint
// angles of the real model, posed by MuJoCo on the server) and the minimum of N critics.
import * as Inputs from "@observablehq/inputs";
import {minCriticsData, minCriticsFigure} from "./min_critics_figure.js";
import {poseFigure} from "./pose_figure.js";

async function pose(env, angles) {
  const query = new URLSearchParams({env, ...angles});
  const response = await fetch(`/api/pose?${query}`, {cache: "no-store"});
  const body = await response.json();
  if (!response.ok) throw new Error(body.error);
  return body;
}

export async function startPoseFigure() {
  const controls = document.getElementById("pose-controls");
  const target = document.getElementById("pose");
  const env = Inputs.radio(["halfcheetah", "hopper", "walker2d"], {label: "robot", value: "halfcheetah"});
  env.id = "pose-env";
  let request = 0;
  let sliders = [];
  async function draw() {
    const mine = ++request;
    const angles = Object.fromEntries(sliders.map((s) => [s.name, s.input.value]));
    try {
      const view = await pose(env.value, angles);
      if (mine !== request) return;  // a newer slider position is on its way
      const figure = poseFigure(view, {document, width: 640});
      figure.id = "pose-figure";
      target.replaceChildren(figure);
    } catch (error) {
      target.textContent = error.message;
    }
  }
  async function build() {
    const view = await pose(env.value, {});
    sliders = view.controls.map((c) => {
      // Continuous (no step): a step grid from the range's end would move the initial angle.
      const input = Inputs.range([c.min, c.max], {label: c.name, value: c.initial, format: (v) => v.toFixed(3)});
      input.dataset.joint = c.name;
      input.addEventListener("input", draw);
      return {name: c.name, input};
    });
    const box = document.createElement("div");
    box.className = "sliders";
    box.append(...sliders.map((s) => s.input));
    controls.replaceChildren(env, box);
    await draw();
  }
  env.addEventListener("input", build);
  await build();
}

export function startMinCriticsFigure() {
  const controls = document.getElementById("critics-controls");
  const target = document.getElementById("critics");
  const note = document.getElementById("critics-note");
  const n = Inputs.range([1, 50], {label: "N critics", step: 1, value: 10});
  n.id = "critics-n";
  function draw() {
    const count = n.value;
    const {gap, predictedGap} = minCriticsData(count);
    const figure = minCriticsFigure(count, {document, width: 640});
    figure.id = "critics-figure";
    target.replaceChildren(figure);
    note.dataset.gap = gap;
    note.dataset.predicted = predictedGap;
    note.textContent = `Averaged over the actions, the minimum of ${count} critics lies ${(-gap).toFixed(2)} σ below the true Q; ` +
      `Elfving's approximation says ${(-predictedGap).toFixed(2)} σ.`;
  }
  n.addEventListener("input", draw);
  controls.replaceChildren(n);
  draw();
}
