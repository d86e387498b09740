// Input → redraw latency of the tuning session in headless Chromium against a live server.
//
//   RESETLAB_URL=http://127.0.0.1:8766/ node bench/ui_latency.mjs [--moves 50] [--interval-ms 16] [--repeat 5] [--param w_r_rad_s] [--http] [--acked] [--playwright]
//
// Drags ω_r (or --param: any parameter; the handle pass only for ω_i, ω_I2, ω_r, ω_b) through 50 positions
// with the slider and with the Bode-plot handle, the page at its top (the time plots below the fold do not follow
// a drag there), then with the slider and the step and sine plots scrolled into view, and reads the app's trace
// (window.__resetlabTrace): for every input (a store revision) the time until a frequency redraw of that
// revision or a later one, and (time plots in view) until the step and sine plots, short horizons while dragging,
// show it too; the noise spectrum follows on release. Each drag starts from a random value near the current one
// of a design no earlier drag has seen (no cache helps, except the drag's own way back: the app remembers the
// drag's answers, so the way out, new positions only, is reported on its own too; both must meet the goal).
//
// The pointer moves as a mouse does: one move every 16 ms (60 Hz) sent without waiting for the page, which takes
// them in at most once per frame (Chromium coalesces pointer moves), so a busy page gets fewer, larger steps.
// --acked waits for the page to take each move before the next one is sent, as Playwright's mouse.move does: the
// page then sets the pace (fewer, larger steps).
// A last pass moves one position at a time and waits for the redraw (pure round trip, no queueing).
//
// The bench drives Chromium over the DevTools protocol directly (bench/page.mjs: only Runtime, Page, Emulation and
// Input), not through Playwright, whose Node process handles every protocol event of the page (each WebSocket frame
// included) on the same 2 cores as the drag; --playwright runs the same drags through Playwright, as the browser
// tests drive the page, to compare.
//
// One drag gives 30–45 inputs, so its p95 is its second or third slowest input and swings from drag to drag on a
// shared machine. Each pass is therefore repeated (--repeat, default 5, the passes interleaved) and judged on the
// median of its drags' p95; every drag's p95 and the p95 of all inputs pooled are printed too.
// Goals: frequency p95 ≤ 50 ms (page at the top), with time plots p95 ≤ 200 ms (time plots in view), ≥ 20
// frequency redraws per second.

import { execFile } from "node:child_process";
import fs from "node:fs";
import { promisify } from "node:util";
import { APP_CHANNELS, drawnAndIdle, drawnKey, serverUrl } from "../../tests/browser/helpers.mjs";
import { cdpPage, playwrightPage } from "./page.mjs";

const args = process.argv.slice(2);
const option = (name, fallback) => {
  const at = args.indexOf(`--${name}`);
  return at >= 0 ? args[at + 1] : fallback;
};
const MOVES = Number(option("moves", 50));
const INTERVAL_MS = Number(option("interval-ms", 16));
const REPEAT = Number(option("repeat", 5));
const PARAM = option("param", "w_r_rad_s");
/** --http: no WebSocket in the page, so the app sends everything over HTTP (to compare with the live socket). */
const HTTP_ONLY = args.includes("--http");
/** --acked: each pointer move waits until the page has taken the previous one (see the top of this file). */
const ACKED = args.includes("--acked");
/** --playwright: drive the page through Playwright instead of the DevTools protocol directly (see page.mjs). */
const PLAYWRIGHT = args.includes("--playwright");
const HANDLE_PARAMS = ["w_i_rad_s", "w_i2_rad_s", "w_r_rad_s", "w_b_rad_s"];
/** Time plots that follow a drag (short horizons); the noise spectrum is recomputed on release. */
const LIVE_TIME_CHANNELS = ["step", "sine"];
const TIME_CHANNELS = ["step", "sine", "noise"];
/** The charts an analysis redraws (data-chart keys). */
const FREQUENCY_CHARTS = ["bode-magnitude", "bode-phase", "harmonic", "sensitivity", "nyquist"];

const sleep = (ms) => new Promise((resolve) => setTimeout(resolve, ms));

/** Poll `predicate(arg)` in the page until it holds (one that throws, e.g. while the page loads, does not). */
async function waitFor(page, predicate, arg, timeoutMs = 60_000) {
  let lastError = null;
  for (const until = Date.now() + timeoutMs; Date.now() < until; await sleep(20)) {
    try {
      if (await page.evaluate(predicate, arg)) return;
    } catch (error) {
      lastError = error;
    }
  }
  throw new Error(`timed out after ${timeoutMs / 1000} s waiting for ${predicate}` +
    (lastError ? ` (last error: ${lastError.message})` : ""));
}

const idle = () => !document.getElementById("busy").hasAttribute("data-busy");

function percentile(values, p) {
  if (values.length === 0) return NaN;
  const sorted = [...values].sort((a, b) => a - b);
  return sorted[Math.min(sorted.length - 1, Math.ceil((p / 100) * sorted.length) - 1)];
}

/** Latency of each input (live store change after `since`) to the first draw covering it, per channel set. */
function latencies(trace, since, channels) {
  const inputs = trace.changes.filter((change) => change.t >= since && change.live);
  const out = [];
  for (const input of inputs) {
    let done = -Infinity;
    let complete = true;
    for (const channel of channels) {
      const draw = trace.draws.find((d) => d.channel === channel && d.revision >= input.revision && d.t >= input.t);
      if (!draw) {
        complete = false;
        break;
      }
      done = Math.max(done, draw.t);
    }
    if (complete) out.push(done - input.t);
  }
  return { values: out, inputs: inputs.length };
}

/** Where the pointer grabs the slider's thumb or the Bode-plot handle, and how many pixels one step moves it. */
async function pointerPath(page, kind) {
  return page.evaluate(({ param, kind }) => {
    const target = document.querySelector(kind === "slider" ? `[data-param=${param}] input[type=range]`
      : `[data-handle=${param}]`);
    const box = target.getBoundingClientRect();
    if (kind === "slider") {
      const x = box.x + 8 + ((box.width - 16) * Number(target.value)) / Number(target.max);
      return { x, y: box.y + box.height / 2, stepPx: 1 };
    }
    return { x: box.x + box.width / 2, y: box.y + box.height / 2, stepPx: 3 };
  }, { param: PARAM, kind });
}

/**
 * A mouse held down on the slider or handle. Without --acked each move goes to the browser without waiting for
 * the page; with --acked (and `acked`) it waits until the page has taken it, as Playwright's mouse.move does.
 */
async function pressedMouse(page, x, y, acked = ACKED) {
  let lastX = x;
  await page.mouse("mouseMoved", x, y, { button: "none" });
  await page.mouse("mousePressed", x, y, { buttons: 1, clickCount: 1 });
  const moves = [];
  return {
    move: async (toX) => {
      lastX = toX;
      const moved = page.mouse("mouseMoved", toX, y, { buttons: 1 });
      moves.push(moved);
      if (acked) await moved;
    },
    settled: () => Promise.all(moves),
    release: () => page.mouse("mouseReleased", lastX, y, { clickCount: 1 }),
  };
}

/** Drag out and back; `direction` −1 (the warm-up) visits other positions, so the measured ones hit no cache. */
async function pacedDrag(page, kind, direction = 1) {
  const { x, y, stepPx } = await pointerPath(page, kind);
  const overlaysBefore = await page.evaluate(() => window.__resetlabTrace.overlays);
  const mouse = await pressedMouse(page, x, y);
  const since = await page.evaluate(() => {
    performance.clearResourceTimings();
    return performance.now();
  });
  const started = Date.now();
  for (let i = 1; i <= MOVES; i++) {
    const offset = i <= MOVES / 2 ? i : Math.max(5, MOVES - i); // out and back, staying near the design
    await mouse.move(x + direction * offset * stepPx);
    await sleep(Math.max(0, started + i * INTERVAL_MS - Date.now()));
  }
  await mouse.settled();
  const dragEnd = await page.evaluate(() => performance.now());
  const releasedAt = dragEnd;
  await mouse.release();
  await waitFor(page, idle);
  await sleep(100);
  const trace = await page.evaluate(() => window.__resetlabTrace);
  const frequency = latencies(trace, since, ["analyze"]);
  // the way out visits new positions only; on the way back the app has the answers of those it asked for
  const wayOut = latencies({ ...trace, changes: trace.changes.filter((c) => c.t < (since + dragEnd) / 2) }, since,
    ["analyze"]);
  const all = latencies(trace, since, ["analyze", ...LIVE_TIME_CHANNELS]);
  const frequencyDraws = trace.draws.filter((d) => d.channel === "analyze" && d.t >= since && d.t <= dragEnd + 1);
  const fps = frequencyDraws.length / ((dragEnd - since) / 1000);
  const fullDraws = TIME_CHANNELS.map((channel) =>
    trace.draws.find((d) => d.channel === channel && !d.live && d.t >= releasedAt)?.t ?? NaN);
  // the server's own time (Server-Timing) and the whole round trip of the live analyses
  // (over the live socket from the app's trace, until the answer reaches the page; over HTTP from Resource
  // Timing with the Server-Timing header, until the network stack has the answer)
  const analyses = await page.evaluate(({ from, end }) => [
    ...window.__resetlabTrace.live.filter((a) => a.path === "analyze" && a.t >= from && a.t - a.roundTripMs <= end)
      .map((a) => ({ serverMs: a.serverMs, totalMs: a.roundTripMs })),
    ...performance.getEntriesByType("resource").filter((e) => e.name.includes("/api/analyze") && e.startTime <= end)
      .map((e) => ({ serverMs: e.serverTiming.find((t) => t.name === "app")?.duration ?? NaN, totalMs: e.duration })),
  ], { from: since, end: dragEnd });
  const inputsPerS = frequency.inputs / ((dragEnd - since) / 1000);
  // frequency-plot redraws drawn over a kept base (ui/charts CurveOverlay) and bases made, from the press on
  const overlay = { overBase: 0, newBase: 0 };
  for (const key of FREQUENCY_CHARTS) {
    for (const count of ["overBase", "newBase"]) {
      overlay[count] += (trace.overlays?.[key]?.[count] ?? 0) - (overlaysBefore?.[key]?.[count] ?? 0);
    }
  }
  return { frequency, wayOut, all, fps, inputsPerS, releaseToFullMs: Math.max(...fullDraws) - releasedAt, analyses,
    overlay };
}

async function stepAndWait(page) {
  const { x, y } = await pointerPath(page, "slider");
  const mouse = await pressedMouse(page, x, y, true);
  const frequencyMs = [];
  const allMs = [];
  for (let i = 1; i <= MOVES; i++) {
    const offset = i <= MOVES / 2 ? i : Math.max(5, MOVES - i);
    const before = await page.evaluate(() => Number(document.body.dataset.revision));
    await mouse.move(x + offset);
    const revision = await page.evaluate(() => Number(document.body.dataset.revision));
    if (revision === before) continue; // the pixel did not change the slider position
    await waitFor(page, (r) => ["drawnAnalyze", "drawnStep", "drawnSine"]
      .every((key) => Number(document.body.dataset[key]) >= r), revision, 30_000);
    const trace = await page.evaluate(() => window.__resetlabTrace);
    const input = trace.changes.find((c) => c.revision === revision);
    const drawAt = (channel) => trace.draws.find((d) => d.channel === channel && d.revision >= revision).t;
    frequencyMs.push(drawAt("analyze") - input.t);
    allMs.push(Math.max(...["analyze", ...LIVE_TIME_CHANNELS].map(drawAt)) - input.t);
  }
  await mouse.release();
  await waitFor(page, idle);
  return { frequencyMs, allMs };
}

const fmt = (values) =>
  `p50 ${percentile(values, 50).toFixed(1)} ms, p95 ${percentile(values, 95).toFixed(1)} ms, max ${Math.max(...values).toFixed(1)} ms (n=${values.length})`;

const numberValue = (page, param) =>
  page.evaluate((name) => Number(document.querySelector(`[data-param=${name}] input[type=number]`).value), param);

/** Type the parameter's value × `scale` into its numeric entry (a committed change) and wait for its answers. */
async function enter(page, param, scale) {
  await page.evaluate(({ name, value }) => {
    const input = document.querySelector(`[data-param=${name}] input[type=number]`);
    input.value = value;
    input.dispatchEvent(new Event("change", { bubbles: true }));
  }, { name: param, value: String(Number(((await numberValue(page, param)) * scale).toPrecision(6))) });
  await waitFor(page, idle);
  await sleep(200);
}

/**
 * A design no earlier run has seen, so no cache (the browser's, or a long-running server's) answers for it: the
 * lead zero ω_d, which every controller has, moved by a random 0.05–0.1 % (invisible in the plots).
 */
const uniqueDesign = (page) =>
  enter(page, PARAM === "w_d_rad_s" ? "w_t_rad_s" : "w_d_rad_s", 1 + 0.0005 * (1 + Math.random()));

/** Scroll the step and sine plots into view, or the page back to its top. */
async function showTimePlots(page, inView) {
  await page.evaluate((show) => {
    if (show) document.querySelector("[data-chart=step]").scrollIntoView({ block: "center" });
    else window.scrollTo(0, 0);
  }, inView);
  await sleep(300); // the app learns what is on screen from an IntersectionObserver
}

/** The parameter's value when the page opened (the paper default unless --param's default is moved). */
let homeValue = NaN;

/** Start each drag from a random value near the page's first one (×10^±0.2; a drag ends a few pixels off its
 * start, so starting from the last drag's end would walk the handle off the plot over many drags). */
async function randomStart(page) {
  if (Number.isNaN(homeValue)) homeValue = await numberValue(page, PARAM);
  await enter(page, PARAM, (homeValue * 10 ** (0.4 * Math.random() - 0.2)) / (await numberValue(page, PARAM)));
}

/**
 * How fast the machine is right now, to read a run's drag figures against: a fixed CPython loop (6 million
 * additions) timed before each drag, alone and two at once, and the share of CPU time the hypervisor took (steal,
 * /proc/stat) over the drags. With two free cores two loops at once take as long as one. PYTHON overrides the
 * interpreter.
 */
function stealTicks() {
  try {
    const cpu = fs.readFileSync("/proc/stat", "utf8").split("\n")[0].trim().split(/\s+/).slice(1, 9).map(Number);
    return { steal: cpu[7], total: cpu.reduce((a, b) => a + b, 0) };
  } catch {
    return { steal: NaN, total: NaN };
  }
}

/** The slowest of `count` CPython loops run at once, in ms. */
async function pythonLoopsMs(count) {
  const code = "import time\nt=time.perf_counter()\ns=0\nfor i in range(6_000_000): s+=i\nprint((time.perf_counter()-t)*1e3)";
  const run = () => promisify(execFile)(process.env.PYTHON ?? "python3", ["-c", code]).then(({ stdout }) => Number(stdout));
  try {
    return Math.max(...(await Promise.all(Array.from({ length: count }, run))));
  } catch {
    return NaN;
  }
}

const median = (values) => percentile(values, 50);
const p95s = (results, pick) => results.map((r) => percentile(pick(r), 95));
const byDrag = (values) => `${values.map((v) => v.toFixed(1)).join(", ")} ms, median ${median(values).toFixed(1)} ms`;

async function main() {
  console.log(`ResetLab UI latency, ${serverUrl()}, ${PARAM}, ${MOVES} positions, pointer move every ${INTERVAL_MS} ms` +
    (ACKED ? " once the page has taken the previous one" : "") +
    (HTTP_ONLY ? ", HTTP only" : ", analyses and simulations over the live socket") + `, ${REPEAT} drags per pass` +
    (PLAYWRIGHT ? ", through Playwright" : ""));
  const page = await (PLAYWRIGHT ? playwrightPage : cdpPage)({
    initScript: HTTP_ONLY ? () => { delete window.WebSocket; } : undefined,
  });
  try {
    await page.goto(serverUrl());
    await waitFor(page, drawnAndIdle, APP_CHANNELS.map(drawnKey));
    await uniqueDesign(page);
    // warm-up drag (the other way): compiles the server's kernels for these structures, warms the browser
    await randomStart(page);
    await pacedDrag(page, "slider", -1);

    // Time plots follow a drag only while they are on screen: the frequency passes drag with the page at its top
    // (time plots below the fold, as a user tuning the loop shape sees it), the last pass with the step and sine
    // plots scrolled into view. The passes take turns, so a slow stretch of the machine hits all of them.
    const kinds = HANDLE_PARAMS.includes(PARAM) ? ["slider", "handle"] : ["slider"];
    const passes = [...kinds.map((kind) => ({ kind, timePlots: false })), { kind: "slider", timePlots: true }];
    const results = passes.map(() => []);
    const machineMs = { alone: [], twoAtOnce: [] };
    const stealBefore = stealTicks();
    for (let drag = 0; drag < REPEAT; drag++) {
      for (const [i, { kind, timePlots }] of passes.entries()) {
        await showTimePlots(page, timePlots);
        await uniqueDesign(page);
        await randomStart(page);
        machineMs.alone.push(await pythonLoopsMs(1));
        machineMs.twoAtOnce.push(await pythonLoopsMs(2));
        results[i].push(await pacedDrag(page, kind));
      }
    }
    const stealAfter = stealTicks();
    let pass = true;
    for (const [i, { kind, timePlots }] of passes.entries()) {
      const drags = results[i];
      const all = (pick) => drags.flatMap(pick);
      const frequency = p95s(drags, (r) => r.frequency.values);
      const wayOut = p95s(drags, (r) => r.wayOut.values);
      const withTime = p95s(drags, (r) => r.all.values);
      const fps = median(drags.map((r) => r.fps));
      const inputs = all((r) => r.frequency.values).length;
      console.log(`\n${PARAM} ${kind}, ${timePlots ? "step and sine plots in view" : "page at the top"}, ${drags.length} paced ` +
        `drags (${inputs} inputs, median ${median(drags.map((r) => r.inputsPerS)).toFixed(1)} per second):`);
      console.log(`  input → frequency plots redrawn, p95 of each drag: ${byDrag(frequency)}` +
        (timePlots ? "" : "  [goal median ≤ 50 ms]"));
      console.log(`    all inputs: ${fmt(all((r) => r.frequency.values))}`);
      console.log(`    way out (new positions), p95 of each drag: ${byDrag(wayOut)}` +
        (timePlots ? "" : "  [goal median ≤ 50 ms]"));
      if (timePlots) {
        console.log(`  input → frequency + step + sine plots (short horizons), p95 of each drag: ${byDrag(withTime)}` +
          "  [goal median ≤ 200 ms]");
        console.log(`    all inputs: ${fmt(all((r) => r.all.values))}`);
      }
      console.log(`  frequency redraws during the drag: median ${fps.toFixed(1)} per second  [goal ≥ 20]`);
      const overlay = (count) => drags.reduce((sum, r) => sum + r.overlay[count], 0);
      console.log(`  plot redraws over a kept base (only the changed curves stroked): ${overlay("overBase")}, ` +
        `by uPlot making a base: ${overlay("newBase")} (${FREQUENCY_CHARTS.length} plots × ${drags.length} drags)`);
      console.log(`  release → full-horizon step, sine and noise plots: median ${median(drags.map((r) => r.releaseToFullMs)).toFixed(0)} ms`);
      console.log(`  live analyses: server ${fmt(all((r) => r.analyses.map((a) => a.serverMs)))}; ` +
        `round trip ${fmt(all((r) => r.analyses.map((a) => a.totalMs)))}`);
      pass &&= (timePlots ? median(withTime) <= 200 : median(frequency) <= 50 && median(wayOut) <= 50) && fps >= 20;
    }
    await uniqueDesign(page);
    await randomStart(page);
    const single = await stepAndWait(page);
    console.log(`\n${PARAM} slider, step and sine plots in view, one position at a time (round trip without queueing):`);
    console.log(`  input → frequency plots redrawn: ${fmt(single.frequencyMs)}`);
    console.log(`  input → frequency + step + sine plots: ${fmt(single.allMs)}`);
    if (page.problems.length) console.log(`\nconsole problems: ${page.problems.join("; ")}`);
    const sweeps = await page.evaluate(() => window.__resetlabTrace.sweeps ?? []);
    const sweepsInDrags = sweeps.filter((s) => s.dragging).length;
    console.log(`\nsimulated closed-loop curves: ${sweeps.length} requests, ${sweepsInDrags} sent during a drag  [goal 0]`);
    if (sweepsInDrags > 0) pass = false;
    const stolen = (100 * (stealAfter.steal - stealBefore.steal)) / (stealAfter.total - stealBefore.total);
    console.log(`\nmachine (before each drag): a fixed CPython loop took ${byDrag(machineMs.alone)}; two at once ` +
      `${byDrag(machineMs.twoAtOnce)}; the hypervisor took ` +
      `${stolen.toFixed(1)} % of the CPU time over the drags (steal)`);
    console.log(`\n${pass ? "goals met" : "goals NOT met"} (paced drags, medians over ${REPEAT} drags per pass)`);
  } finally {
    await page.close();
  }
}

await main();
