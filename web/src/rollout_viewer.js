// The rollout viewer: pick a run and one of its checkpoints; the server runs the checkpoint's
// deterministic policy for an episode in MuJoCo (/api/rollout) and the page animates the robot
// from the model's body frames and capsule sizes, with play, pause and scrub, and under it the
// reward and the critic ensemble's min / mean / max Q along the trajectory.
import * as Inputs from "@observablehq/inputs";
import * as Plot from "@observablehq/plot";
import {whenCheckpointRunsChange} from "./checkpoint_runs.js";
import {poseFigure} from "./pose_figure.js";

// The side view of frame t, in the pose figure's shape.
function frameView(rollout, t) {
  const f = rollout.frames[t];
  const geoms = rollout.geoms.map((g, i) => ({...g, from: [f.geoms[4 * i], f.geoms[4 * i + 1]], to: [f.geoms[4 * i + 2], f.geoms[4 * i + 3]]}));
  const joints = rollout.joint_names.map((name, i) => ({name, anchor: [f.joints[2 * i], f.joints[2 * i + 1]]}));
  return {geoms, joints};
}

function tracesFigure(rollout, t) {
  const steps = rollout.steps;
  const q = steps.filter((s) => s.q_min != null);
  return Plot.plot({
    document,
    width: 640,
    height: 220,
    style: {fontFamily: "sans-serif", fontSize: "10px", background: "white"},
    x: {label: "step", domain: [1, steps.length]},
    y: {label: "reward, Q", grid: true},
    color: {legend: true, domain: ["reward", "Q min", "Q mean", "Q max"], range: ["#2ca02c", "#d62728", "#1f77b4", "#9467bd"]},
    marks: [
      Plot.areaY(q, {x: "t", y1: "q_min", y2: "q_max", fill: "#1f77b4", fillOpacity: 0.12}),
      Plot.lineY(steps, {x: "t", y: "reward", stroke: () => "reward", strokeWidth: 1}),
      Plot.lineY(q, {x: "t", y: "q_min", stroke: () => "Q min"}),
      Plot.lineY(q, {x: "t", y: "q_mean", stroke: () => "Q mean"}),
      Plot.lineY(q, {x: "t", y: "q_max", stroke: () => "Q max"}),
      Plot.ruleX([t + 1], {stroke: "#333"}),
    ],
  });
}

export function startRolloutViewer(getRuns) {
  const controls = document.getElementById("rollout-controls");
  const stage = document.getElementById("rollout");
  const traces = document.getElementById("rollout-traces");
  const note = document.getElementById("rollout-note");
  // Playing: step t is where the clock says, (now − started) / dt steps from where play began,
  // so the robot moves in real time at any screen rate (the hopper's 125 steps per second are
  // more than a 60 Hz screen's frames: some steps are not drawn).
  let rollout = null, t = 0, playing = false, startedAt = 0, startedStep = 0, scrub = null, play = null;
  let frameRequest = 0;  // the pending animation frame, so that one clock drives the robot at a time

  function draw() {
    if (!rollout) return;
    const view = frameView(rollout, t);
    const torso = view.geoms[0];
    const figure = poseFigure(view, {document, width: 640, centerX: (torso.from[0] + torso.to[0]) / 2});
    figure.id = "rollout-figure";
    figure.dataset.step = String(t + 1);
    stage.replaceChildren(figure);
    traces.replaceChildren(tracesFigure(rollout, t));
    const s = rollout.steps[t];
    const q = s.q_min == null ? (rollout.q_note ? `no Q: ${rollout.q_note}` : "") : `Q min ${s.q_min.toFixed(2)}, mean ${s.q_mean.toFixed(2)}, max ${s.q_max.toFixed(2)}`;
    note.textContent = `${rollout.env}, ${rollout.checkpoint}, seed ${rollout.seed}: step ${t + 1} of ${rollout.length}, reward ${s.reward.toFixed(3)}; ${q}. ` +
      `Episode return ${rollout.return.toFixed(1)} (normalised score ${rollout.normalized_score.toFixed(1)}).`;
  }

  function tick(now) {
    if (!playing || !rollout) return;
    // A frame's timestamp is when the frame began, which can be a little before the click that
    // started play: time before startedAt counts as none, or step 0 would go to −1.
    const elapsed = Math.max(0, now - startedAt);
    const step = (startedStep + Math.floor(elapsed / (rollout.dt * 1000))) % rollout.frames.length;
    if (step !== t) {
      t = step;
      scrub.value = t;
      draw();
    }
    frameRequest = requestAnimationFrame(tick);
  }

  async function load(runId, checkpoint, seed) {
    note.textContent = "Rolling out…";
    const query = new URLSearchParams({run: runId, checkpoint, seed: String(seed)});
    const response = await fetch(`/api/rollout?${query}`, {cache: "no-store"});
    const body = await response.json();
    if (!response.ok) {
      note.textContent = body.error;
      return;
    }
    rollout = body;
    t = 0;
    playing = false;  // a new episode starts paused, at its first step
    cancelAnimationFrame(frameRequest);
    scrub = Inputs.range([0, rollout.frames.length - 1], {label: "step", step: 1, value: 0});
    scrub.id = "rollout-scrub";
    scrub.addEventListener("input", () => {
      t = scrub.value;
      startedAt = performance.now();  // playing on from the step scrubbed to
      startedStep = t;
      draw();
    });
    play = Inputs.button([["play / pause", () => {
      playing = !playing;
      cancelAnimationFrame(frameRequest);
      if (playing) {
        startedAt = performance.now();
        startedStep = t;
        frameRequest = requestAnimationFrame(tick);
      }
    }]]);
    play.id = "rollout-play";
    // The same episode as a video, rendered by MuJoCo on the server (edac render's code).
    const video = Inputs.button([["video of this rollout", () => {
      const player = document.createElement("video");
      player.controls = true;
      player.autoplay = true;
      player.width = 480;
      player.src = `/api/rollout/video?${query}`;
      document.getElementById("rollout-video").replaceChildren(player, Object.assign(document.createElement("p"),
        {className: "note", textContent: "Rendering on the server (MuJoCo, software OpenGL): about 12 s for 1000 steps; kept, so it plays at once the next time."}));
    }]]);
    video.id = "rollout-video-button";
    document.getElementById("rollout-player").replaceChildren(play, scrub, video);
    draw();
  }

  return whenCheckpointRunsChange(getRuns, controls, (runs) => {
    const run = Inputs.select(runs, {label: "run", format: (r) => r.id});
    run.id = "rollout-run";
    const checkpointBox = document.createElement("span");
    let checkpoint = null;
    const pick = () => {
      const names = run.value.checkpoints;
      checkpoint = Inputs.select(names, {label: "checkpoint", value: run.value.default_checkpoint});
      checkpoint.id = "rollout-checkpoint";
      checkpointBox.replaceChildren(checkpoint);
    };
    run.addEventListener("input", pick);
    pick();
    const seed = Inputs.number({label: "seed", value: 0, step: 1, min: 0});
    const go = Inputs.button([["roll out", () => load(run.value.id, checkpoint.value, seed.value)]]);
    go.id = "rollout-go";
    controls.replaceChildren(run, checkpointBox, seed, go);
  });
}
