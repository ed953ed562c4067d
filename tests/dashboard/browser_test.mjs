// The dashboard in a real browser: Debian's Chromium driven by Playwright (playwright-core from
// web/node_modules, no browser download). On the fixture runs folder (fixture.py): the runs
// table lists every run and sorts and filters, the curve of a run being written has a point per
// complete metrics line and gains one when a line is appended, grouping draws one line per
// group with the published score of the runs' task as a dashed reference line (none for a task
// with no published score); the sweep's report page shows edac report's tables and figure.
// Screenshots go to SHOT_DIR.
//   node browser_test.mjs EDAC WORK SHOT_DIR
import {execFileSync, spawn} from "node:child_process";
import {appendFileSync, mkdirSync, writeFileSync} from "node:fs";
import {createRequire} from "node:module";
import {dirname, join} from "node:path";
import {fileURLToPath} from "node:url";

const here = dirname(fileURLToPath(import.meta.url));
const require = createRequire(join(here, "../../web/package.json"));
const {chromium} = require("playwright-core");
const [edac, work, shots] = process.argv.slice(2);
mkdirSync(shots, {recursive: true});

const failures = [];
function check(condition, what) {
  if (!condition) {
    failures.push(what);
    console.log("FAIL:", what);
  }
}

const runs = execFileSync("/usr/bin/python3", [join(here, "fixture.py"), edac, work], {encoding: "utf8"}).trim();
const server = spawn(edac, ["dashboard", "--runs", runs, "--port", "0"], {stdio: ["ignore", "pipe", "inherit"]});
const port = await new Promise((resolve, reject) => {
  let text = "";
  server.stdout.on("data", (chunk) => {
    text += chunk;
    const m = text.match(/http:\/\/127\.0\.0\.1:(\d+)\//);
    if (m) resolve(Number(m[1]));
  });
  server.on("exit", (code) => reject(new Error(`the dashboard exited with ${code}: ${text}`)));
});

// Polls `probe` until it returns true (the page refreshes every 2 s), for up to `ms`.
async function until(probe, ms = 10000) {
  const end = Date.now() + ms;
  while (Date.now() < end) {
    if (await probe()) return true;
    await new Promise((r) => setTimeout(r, 200));
  }
  return false;
}

const browser = await chromium.launch({executablePath: "/usr/bin/chromium", headless: true, args: ["--no-sandbox"]});
try {
  const page = await browser.newPage({viewport: {width: 1280, height: 1000}});
  const pageErrors = [];
  page.on("pageerror", (e) => pageErrors.push(String(e)));
  // Every animation frame's timestamp is made 500 ms older than the frame: a frame's timestamp is
  // when it began, which can be before the click that started play (CI once played from step 0
  // to step −1 and stopped); this makes that happen on every play, however slow the machine.
  await page.addInitScript(() => {
    const request = window.requestAnimationFrame.bind(window);
    window.requestAnimationFrame = (callback) => request((now) => callback(now - 500));
  });
  await page.goto(`http://127.0.0.1:${port}/`);
  const rows = page.locator("table.runs tbody tr");
  check(await until(async () => (await rows.count()) === 6), `runs table rows: ${await rows.count()} (want 6)`);
  const ids = await page.locator("table.runs tbody tr").evaluateAll((trs) => trs.map((tr) => tr.dataset.run));
  check(JSON.stringify(ids) === JSON.stringify(["broken", "orphan", "sweep/n10-seed0", "sweep/n10-seed1", "sweep/n20-seed0", "trained"]), `rows ${ids}`);
  check((await page.locator('tr[data-run="broken"]').innerText()).includes("unreadable: "), "a damaged run shows as unreadable: reason");
  const dots = page.locator("#curve-figure g[aria-label=dot] circle");
  check(await until(async () => (await dots.count()) === 4 + 4 + 2 + 1 + 2), `every run's points: ${await dots.count()} (want 13: orphan's 1, trained's 2)`);
  await page.screenshot({path: join(shots, "dashboard-all-runs.png"), fullPage: true});

  // Sorting by best score, high first (a second click), and filtering.
  await page.click('th[data-key="best_score"]');
  await page.click('th[data-key="best_score"]');
  const first = await rows.first().getAttribute("data-run");
  check(first === "sweep/n10-seed1", `sorted by best score, highest first: ${first}`);
  await page.fill("#filter input", "n10");
  check(await until(async () => (await rows.count()) === 2), `filter 'n10': ${await rows.count()} rows`);
  check(await until(async () => (await dots.count()) === 4 + 4), `the filtered runs' points: ${await dots.count()} (want 8)`);
  // A filter that leaves no run draws none (not every run).
  await page.fill("#filter input", "no-such-run");
  check(await until(async () => (await page.locator("#curves").innerText()).includes("No run matches the filter")),
    `a filter matching nothing: ${await page.locator("#curves").innerText()}`);
  check((await dots.count()) === 0, `no points drawn for no run: ${await dots.count()}`);
  await page.fill("#filter input", "");

  // One run being written: a point per complete line, one more when a line is appended.
  await page.check('tr[data-run="sweep/n20-seed0"] input[type=checkbox]');
  check(await until(async () => (await dots.count()) === 2), `the checked run's points: ${await dots.count()} (want 2)`);
  // fixture.py left '{"epoch": 3, "updates": 3' half-written: the rest of that line.
  appendFileSync(join(runs, "sweep/n20-seed0/metrics.jsonl"), '000, "critic_loss": 0.3, "q_mean": 30.0, "normalized_score": 25.0}\n');
  check(await until(async () => (await dots.count()) === 3), `after a line is appended: ${await dots.count()} points (want 3)`);
  await page.screenshot({path: join(shots, "dashboard-live-run.png"), fullPage: true});

  // Grouped by num_critics over the sweep's three runs: two lines, two labels.
  await page.check('tr[data-run="sweep/n10-seed0"] input[type=checkbox]');
  await page.check('tr[data-run="sweep/n10-seed1"] input[type=checkbox]');
  await page.selectOption("#group-by select", "num_critics");
  const lines = page.locator("#curve-figure g[aria-label=line] path");
  const labels = () => page.locator("#curve-figure g[aria-label=text] text").allTextContents();
  check(await until(async () => JSON.stringify((await labels()).sort()) === '["num_critics=10","num_critics=20"]'),
    `group labels ${await labels()}`);
  check((await lines.count()) === 2, `grouped lines: ${await lines.count()} (want 2)`);
  // Their task (EDAC on halfcheetah-random) has the paper's published score: a dashed line with its label.
  const referenceLabels = () => page.locator("#curve-figure g[aria-label='reference label'] text").allTextContents();
  check(await until(async () => JSON.stringify(await referenceLabels()) === '["paper edac 28.4"]'), `reference labels ${await referenceLabels()}`);
  check((await page.locator("#curve-figure g[aria-label=reference] line").count()) === 1, "one reference line");
  await page.screenshot({path: join(shots, "dashboard-grouped.png"), fullPage: true});

  // The report page: the sweep's report (fixture.py: edac report grouped by num_critics) as
  // its tables, ours beside the paper's, and its learning curves with the published score.
  const chosenReport = () => page.locator("#report-choice select").evaluate((e) => e.options[e.selectedIndex].textContent).catch(() => "");
  check(await until(async () => (await chosenReport()) === "sweep/report (report)"), `the sweep's report is listed and shown: ${await chosenReport()}`);
  const cellsOf = (selector) => page.locator(selector).evaluateAll((cells) => cells.map((c) => c.textContent));
  check(await until(async () => (await page.locator("table[data-table=last] tbody tr").count()) === 1), "one task in the report");
  const header = await cellsOf("table[data-table=last] th");
  check(JSON.stringify(header) === JSON.stringify(["task", "num_critics 10", "num_critics 20", "edac (paper)", "edac (CORL last)"]),
    `report columns ${header}`);
  const last = await cellsOf("table[data-table=last] tr[data-task=halfcheetah-random] td");
  check(JSON.stringify(last) === JSON.stringify(["halfcheetah-random", "45.0 ± 5.0 (2 seeds, 4k)", "15.0 (1 seed, 2k)", "28.4 ± 1.0", "–"]),
    `the last evaluations, mean ± std over seeds beside the paper's: ${last}`);
  const best = await cellsOf("table[data-table=best] tr[data-task=halfcheetah-random] td");
  check(best[1] === "45.0 ± 5.0 (2 seeds, 4k)" && best.length === 4, `best: ${best}`);
  const reportFigure = page.locator("#report-figure-0");
  check((await reportFigure.locator("g[aria-label=line] path").count()) === 2, "the report's figure: a line per group");
  check(JSON.stringify(await reportFigure.locator("g[aria-label='reference label'] text").allTextContents()) === '["paper edac 28.4"]',
    "the report's figure: the paper's score");
  await page.locator("#report").screenshot({path: join(shots, "report.png")});

  // The pose figure: moving the back thigh's slider moves the joints below it (shin, foot) to
  // where MuJoCo's forward kinematics puts them, and leaves the front leg where it was.
  const markers = async () =>
    Object.fromEntries((await page.locator("#pose-figure g[aria-label=dot] title").allTextContents()).map((t) => {
      const [name, x, z] = t.split(" ");
      return [name, [Number(x), Number(z)]];
    }));
  check(await until(async () => Object.keys(await markers()).length === 6), `cheetah joints drawn: ${Object.keys(await markers())}`);
  const before = await markers();
  const expected = await page.evaluate(async () => (await (await fetch("/api/pose?env=halfcheetah&bthigh=0.4")).json()).joints);
  await page.fill('[data-joint="bthigh"] input[type=number]', "0.4");
  const near = (p, q) => Math.abs(p[0] - q[0]) < 1e-3 && Math.abs(p[1] - q[1]) < 1e-3;
  check(await until(async () => {
    const now = await markers();
    return expected.every((j) => now[j.name] && near(now[j.name], j.anchor));
  }), `joints after bthigh = 0.4: ${JSON.stringify(await markers())} (MuJoCo: ${JSON.stringify(expected)})`);
  const after = await markers();
  check(!near(before.bshin, after.bshin) && !near(before.bfoot, after.bfoot) && near(before.fthigh, after.fthigh),
    `bthigh moves bshin and bfoot only: ${JSON.stringify(before)} -> ${JSON.stringify(after)}`);
  await page.locator("#pose-figure").screenshot({path: join(shots, "pose-halfcheetah.png")});
  for (const [robot, joints] of [["hopper", 3], ["walker2d", 6]]) {
    await page.locator("#pose-env label", {hasText: robot}).click();
    check(await until(async () => Object.keys(await markers()).length === joints), `${robot}: ${Object.keys(await markers())}`);
    await page.locator("#pose-figure").screenshot({path: join(shots, `pose-${robot}.png`)});
  }

  // The minimum of N critics sinks as N grows, as Elfving's approximation says.
  const gapAt = async (n) => {
    await page.fill("#critics-n input[type=number]", String(n));
    await until(async () => (await page.locator("#critics-figure g[aria-label=line]").first().locator("path").count()) === n);
    const note = page.locator("#critics-note");
    return [Number(await note.getAttribute("data-gap")), Number(await note.getAttribute("data-predicted"))];
  };
  const [gap2, predicted2] = await gapAt(2);
  const [gap20, predicted20] = await gapAt(20);
  check(gap20 < gap2 && predicted20 < predicted2, `min of N critics: N=2 ${gap2} (Elfving ${predicted2}), N=20 ${gap20} (${predicted20})`);
  // The exact expected minimum of 20 standard normals is −1.8675; Elfving's approximation 1.880.
  check(Math.abs(-predicted20 - 1.8675) < 0.02, `Elfving's shift for N = 20: ${-predicted20} (exact 1.8675)`);
  await page.locator("#critics-figure").screenshot({path: join(shots, "min-of-20-critics.png")});
  // Its panel from the trained run's checkpoint: its 3 critics drawn at a dataset state.
  await page.selectOption("#critics-run select", {label: "trained"});
  await page.fill("#critics-row input", "5");
  await page.fill("#critics-dim input", "2");
  await page.click("#critics-go button");
  const panelLines = page.locator("#critics-panel-figure g[aria-label=line]").first().locator("path");
  check(await until(async () => (await panelLines.count()) === 3), `the checkpoint's critics: ${await panelLines.count()} lines (want 3)`);
  await page.locator("#critics-panel-figure").screenshot({path: join(shots, "critics-of-a-checkpoint.png")});

  // The rollout viewer: the trained run's best checkpoint plays; scrubbing moves the robot.
  await page.click("#rollout-go button");
  const figure = page.locator("#rollout-figure");
  check(await until(async () => (await figure.count()) === 1), "the rollout is drawn");
  const torso = async () => (await page.locator("#rollout-figure g[aria-label=dot] title").allTextContents()).join("|");
  const firstPose = await torso();
  await page.click("#rollout-play button");
  check(await until(async () => Number(await figure.getAttribute("data-step")) > 20), "play advances the steps");
  await page.click("#rollout-play button");
  await page.fill("#rollout-scrub input[type=number]", "500");
  check(await until(async () => (await figure.getAttribute("data-step")) === "501" && (await torso()) !== firstPose), "scrubbing to step 501 moves the robot");
  check((await page.locator("#rollout-note").innerText()).includes("Q min"), "the critics' Q is shown");
  await page.locator("#rollout-figure").screenshot({path: join(shots, "rollout.png")});
  await page.locator("#rollout-traces").screenshot({path: join(shots, "rollout-traces.png")});

  // A run of a task with no published score (hopper-custom-v2): its curve has no reference line.
  const custom = join(runs, "custom", "hopper-custom");
  mkdirSync(custom, {recursive: true});
  writeFileSync(join(custom, "config.yaml"), execFileSync(edac, ["train", "--print-config", "--env_name", "hopper-custom-v2",
    "--num_epochs", "2", "--num_updates_on_epoch", "1000", "--run_dir", custom], {encoding: "utf8"}));
  writeFileSync(join(custom, "metrics.jsonl"), [1, 2].map((e) => JSON.stringify({epoch: e, updates: 1000 * e, normalized_score: 30 * e}) + "\n").join(""));
  await page.reload();
  await page.fill("#filter input", "hopper-custom");
  check(await until(async () => (await rows.count()) === 1 && (await dots.count()) === 2), `the custom run alone: ${await rows.count()} rows, ${await dots.count()} points`);
  check((await page.locator("#curve-figure g[aria-label='reference label'] text").count()) === 0 &&
    (await page.locator("#curve-figure g[aria-label=reference] line").count()) === 0, "no reference line for a task with no published score");
  await page.fill("#filter input", "n10-seed0");
  check(await until(async () => JSON.stringify(await referenceLabels()) === '["paper edac 28.4"]'), `and one for halfcheetah-random again: ${await referenceLabels()}`);
  check(pageErrors.length === 0, `page errors: ${pageErrors}`);
} finally {
  await browser.close();
  server.kill("SIGINT");
}
if (failures.length) {
  console.log(`${failures.length} failures`);
  process.exit(1);
}
console.log(`dashboard in Chromium: all checks passed (screenshots in ${shots})`);
