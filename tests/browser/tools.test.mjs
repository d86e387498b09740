// Browser tests of the stability badges, the CgLp tuner, the controller export and the 3D stage view, against a
// live server: RESETLAB_URL=http://127.0.0.1:8766/ (run with `npm run test:browser` in frontend/).

import { after, before, describe, test } from "node:test";
import assert from "node:assert/strict";
import path from "node:path";
import { readFile } from "node:fs/promises";
import {
  drawnAnalysisRevision, launchBrowser, marginText, newPage, openApp, SCREENSHOT_DIR, serverUrl, waitForDrawn,
  pressSliderThumb, waitForCurrentAnalysis, waitForNewAnalysis,
  PRESET_IDS, sharedBrowser,
} from "./helpers.mjs";

const IDS = PRESET_IDS;
const { withPage } = sharedBrowser();

const stabilityCell = (page, id) => page.locator(`[data-table=margins] [data-controller=${id}] [data-metric=stability]`);

async function waitForStability(page, timeoutMs = 30_000) {
  await page.waitForFunction(() => {
    const cells = [...document.querySelectorAll("[data-table=margins] [data-metric=stability]")];
    return cells.length === 8 && cells.every((cell) => cell.querySelector(".badge") && !cell.hasAttribute("data-stale"));
  }, null, { timeout: timeoutMs });
}

async function getViz() {
  const response = await fetch(new URL("api/viz", serverUrl()));
  return response.json();
}

describe("ResetLab tools: stability, tuning, export, 3D view", () => {
  test("the stability column shows H_β certified for PID and a badge in all eight rows; FRF → needs a model", async () => {
    await withPage(async ({ page, problems }) => {
      await openApp(page);
      await waitForStability(page);
      assert.match(await stabilityCell(page, "pid").innerText(), /H_β certified/);
      for (const id of IDS) {
        const text = await stabilityCell(page, id).innerText();
        assert.match(text, /certified/, `${id}: ${text}`);
        const title = await stabilityCell(page, id).getAttribute("title");
        assert.match(title, /test: .*H_beta/, `${id} tooltip names the test`);
        assert.match(title, /assumptions:/);
      }
      // a base-linear unstable loop gets the red badge
      const unstable = await page.locator("[data-metric=stability] .badge-bad").count();
      const flagged = await page.locator("[data-metric=stability][data-base-linear-stable=false]").count();
      assert.equal(unstable, flagged);
      // a change of a parameter re-tests on commit (release / entry), not while dragging
      const requests = [];
      page.on("request", (request) => request.url().endsWith("/api/stability") && requests.push(request.postDataJSON()));
      const revision = await drawnAnalysisRevision(page);
      const kp = page.locator("[data-param=k_p] input[type=number]");
      await kp.fill("4");
      await kp.press("Enter");
      await waitForNewAnalysis(page, revision);
      await waitForStability(page);
      assert.equal(requests.length, 1);
      assert.equal(requests[0].controllers.length, 8);
      assert.equal(requests[0].controllers[0].params.k_p, 4);
      // a measured FRF cannot be tested
      const lines = ["freq_hz,mag_db,phase_deg"];
      for (let i = 0; i <= 100; i++) {
        const freqHz = 10 ** (-1 + (5 * i) / 100);
        const w = 2 * Math.PI * freqHz;
        const re = 83.574 ** 2 - w * w;
        const im = 2 * 0.02 * 83.574 * w;
        lines.push(`${freqHz},${20 * Math.log10(5.05e4 / Math.hypot(re, im))},${(-Math.atan2(im, re) - w * 4.848e-4) * 180 / Math.PI}`);
      }
      await page.locator("[data-plant-kind=frd]").check();
      await page.locator("[data-plant=frf-file]").setInputFiles({
        name: "stage.csv", mimeType: "text/csv", buffer: Buffer.from(lines.join("\n")),
      });
      await page.waitForFunction(() => document.querySelector("[data-controller=pid] [data-metric=stability]")
        ?.textContent.includes("needs a model"));
      for (const id of IDS) assert.match(await stabilityCell(page, id).innerText(), /needs a model/);
      assert.deepEqual(problems, []);
    });
  });

  test("a drag asks for analyses without closed_loop over the live socket and no stability test; the release asks for both", async () => {
    await withPage(async ({ page, problems }) => {
      let watching = false;
      const analyze = []; // {via, body} in the order sent
      const stability = [];
      const answers = new Map();
      page.on("websocket", (socket) => {
        assert.match(socket.url(), /\/api\/live$/);
        socket.on("framesent", ({ payload }) => {
          const message = JSON.parse(payload);
          if (watching && message.path === "analyze") analyze.push({ via: "socket", body: message.body });
        });
        socket.on("framereceived", ({ payload }) => {
          const reply = JSON.parse(payload);
          answers.set(reply.id, reply.status);
        });
      });
      page.on("request", (request) => {
        if (!watching) return;
        if (request.url().endsWith("/api/analyze")) analyze.push({ via: "http", body: request.postDataJSON() });
        if (request.url().endsWith("/api/stability")) stability.push(Date.now());
      });
      await openApp(page);
      await waitForStability(page);
      watching = true;
      const pseudoBefore = await page.locator("[data-chart=pseudo-sensitivity]").getAttribute("data-series-shown");
      const { x, y } = await pressSliderThumb(page, "[data-param=w_r_rad_s] input[type=range]");
      for (let i = 1; i <= 15; i++) {
        await page.mouse.move(x - 2 * i, y);
        await page.waitForTimeout(40);
      }
      // while dragging: no stability test, the pseudo-sensitivity plot keeps its curves
      await waitForCurrentAnalysis(page);
      assert.ok(await page.locator("[data-chart=bode-magnitude]").getAttribute("data-busy") !== null,
        "the frequency plots stay marked busy while dragging");
      assert.equal(stability.length, 0, "no stability test during a drag");
      assert.equal(await page.locator("[data-chart=pseudo-sensitivity]").getAttribute("data-series-shown"), pseudoBefore);
      assert.ok(await page.locator("[data-metric=stability][data-stale]").count() > 0, "verdicts dimmed while dragging");
      const live = analyze.length;
      assert.ok(live >= 1 && analyze.every(({ body }) => body.closed_loop === false), "live requests leave out closed_loop");
      // small answers (at most 4 controllers × 320 frequencies) go over the socket, larger ones over HTTP; once
      // the app has learnt that ω_r enters one controller, the drag asks for that one only
      for (const { via, body } of analyze) assert.equal(via, body.controllers.length <= 4 ? "socket" : "http");
      assert.ok(analyze.some(({ via }) => via === "socket"));
      await page.mouse.up();
      await waitForDrawn(page, ["analyze", "step", "sine", "noise"]);
      await waitForStability(page);
      assert.ok(analyze.length > live);
      const last = analyze.at(-1);
      assert.notEqual(last.body.closed_loop, false, "the release asks for the closed loop");
      assert.equal(last.body.controllers.length, 8);
      assert.equal(last.via, "http", "eight controllers with the closed loop: a large answer, over HTTP");
      assert.equal(stability.length, 1, "one stability test on release");
      assert.ok(answers.size >= live && [...answers.values()].every((status) => status === 200),
        "every socket request was answered");
      assert.equal(await page.locator("[data-chart=pseudo-sensitivity]").getAttribute("data-series-shown"), pseudoBefore);
      assert.deepEqual(problems, []);
    });
  });

  test("tuning CgLp (maxiter 1, popsize 3, 2 s) finishes, plots the designs, and apply changes ω_r and the PM", async () => {
    await withPage(async ({ page, problems }) => {
      await openApp(page);
      const wrInput = page.locator("[data-param=w_r_rad_s] input[type=number]");
      const wrBefore = await wrInput.inputValue();
      const pmBefore = await marginText(page, "cglp_pi2d", "pm");
      await page.locator("[data-tune-input=maxiter]").fill("1");
      await page.locator("[data-tune-input=popsize]").fill("3");
      await page.locator("[data-tune-input=duration_s]").fill("2");
      const polls = [];
      page.on("request", (request) => /\/api\/tune\/[0-9a-f]+$/.test(request.url()) && polls.push(Date.now()));
      const started = page.waitForRequest((request) => request.url().endsWith("/api/tune") && request.method() === "POST");
      await page.locator("[data-action=tune-start]").click();
      const body = (await started).postDataJSON();
      assert.equal(body.maxiter, 1);
      assert.equal(body.popsize, 3);
      assert.equal(body.duration_s, 2);
      assert.equal(body.pm_floor_deg, 25);
      assert.deepEqual(body.band_hz, [0.5, 30]);
      assert.ok(Math.abs(body.params.w_r_rad_s / (2 * Math.PI) - Number(wrBefore)) < 0.01, "tunes from the current design");
      await page.waitForSelector("[data-panel=tune][data-done]", { timeout: 120_000 });
      assert.ok(polls.length >= 1);
      assert.equal(await page.locator("[data-tune=progress]").evaluate((bar) => bar.value), 1);
      const points = Number(await page.locator("[data-chart=tune-scatter]").getAttribute("data-points"));
      assert.ok(points >= 3, `scatter points ${points}`);
      assert.ok(await page.locator("[data-chart=tune-scatter] canvas").first().isVisible());
      for (const key of ["w_r_rad_s", "gamma", "rms", "phase_margin_deg"]) {
        const text = await page.locator(`[data-tune-result=${key}]`).innerText();
        assert.ok(Number.isFinite(Number(text)), `best ${key}: ${text}`);
      }
      const apply = page.locator("[data-action=tune-apply]");
      assert.ok(await apply.isEnabled());
      const bestWr = Number(await page.locator("[data-tune-result=w_r_rad_s]").innerText()); // display unit (Hz)
      const revision = await drawnAnalysisRevision(page);
      await apply.click();
      await waitForNewAnalysis(page, revision);
      await waitForDrawn(page, ["analyze"]);
      const wrAfter = await wrInput.inputValue();
      assert.notEqual(wrAfter, wrBefore);
      assert.ok(Math.abs(Number(wrAfter) - bestWr) / bestWr < 1e-3, `ω_r ${wrAfter} vs best ${bestWr}`);
      // (content-visibility: a table off screen has no rendered text)
      await page.locator("[data-table=margins]").scrollIntoViewIfNeeded();
      await page.waitForFunction(() => document.querySelector("[data-table=margins] [data-controller=cglp_pi2d] " +
        "[data-metric=pm]")?.innerText.trim() !== "");
      const pmAfter = await marginText(page, "cglp_pi2d", "pm");
      assert.notEqual(pmAfter, pmBefore);
      await page.locator("[data-panel=tune]").scrollIntoViewIfNeeded();
      const bestPm = Number(await page.locator("[data-tune-result=phase_margin_deg]").innerText());
      assert.ok(Math.abs(Number(pmAfter) - bestPm) < 0.5, `PM ${pmAfter} vs tuned ${bestPm}`);
      assert.ok(await apply.isDisabled(), "apply is disabled once applied");
      assert.match(location(page), /w_r_rad_s=/);
      await page.locator("[data-panel=tune]").screenshot({ path: path.join(SCREENSHOT_DIR, "tune.png") });
      assert.deepEqual(problems, []);
    });
  });

  test("the tuner says why its best is what it is; cancel stops the job on the server and keeps the best so far", async () => {
    await withPage(async ({ page, problems }) => {
      await openApp(page);
      // a PM floor outside (0°, 90°) is refused at its field, in the form's words, with no request
      const posts = [];
      page.on("request", (request) => request.url().endsWith("/api/tune") && request.method() === "POST" &&
        posts.push(request));
      await page.locator("[data-tune-input=pm_floor_deg]").fill("-5");
      await page.locator("[data-action=tune-start]").click();
      const fieldError = page.locator("[data-error-for=tune-pm_floor_deg]");
      await fieldError.waitFor({ state: "visible" });
      assert.equal(await fieldError.innerText(), "PM floor must be greater than 0° and less than 90°, not -5°");
      assert.equal(await page.locator("[data-tune-input=pm_floor_deg]").getAttribute("aria-invalid"), "true");
      assert.match(await page.locator("[data-tune-field=pm_floor_deg] label").innerText(), /^PM floor \(°\)$/);
      assert.equal(posts.length, 0);

      // a long run, cancelled once a few designs are in
      await page.locator("[data-tune-input=pm_floor_deg]").fill("25");
      await page.locator("[data-tune-input=maxiter]").fill("20");
      await page.locator("[data-tune-input=popsize]").fill("15");
      await page.locator("[data-tune-input=duration_s]").fill("2");
      const started = page.waitForResponse((r) => r.url().endsWith("/api/tune") && r.request().method() === "POST");
      await page.locator("[data-action=tune-start]").click();
      const jobId = (await (await started).json()).job_id;
      const button = page.locator("[data-action=tune-start]");
      assert.equal(await button.innerText(), "cancel");
      await page.waitForFunction(() => Number(document.querySelector("[data-chart=tune-scatter]").dataset.points) >= 3,
        null, { timeout: 60_000 });
      const cancelled = page.waitForResponse((r) => r.url().endsWith(`/api/tune/${jobId}`) && r.request().method() === "DELETE");
      await button.click();
      assert.equal((await cancelled).status(), 200);
      await page.waitForSelector("[data-panel=tune][data-done=cancelled]", { timeout: 10_000 });
      assert.match(await page.locator("[data-tune-status]").innerText(), /^cancelled after \d+ s: \d+ designs/);
      const reasons = await page.locator("[data-tune-reasons] li").allInnerTexts();
      assert.match(reasons[0], /^The baseline \(the current design\) is infeasible: its PM is 20\.6°, 4\.39° below the 25° floor\.$/);
      assert.match(reasons.at(-1), /^Cancelled after \d+ designs: the best so far is kept\.$/);
      assert.equal(await button.innerText(), "start tuning");
      // on the server the job has stopped: cancelled, and no more designs are tried
      const status = await (await fetch(new URL(`api/tune/${jobId}`, serverUrl()))).json();
      assert.equal(status.status, "cancelled");
      await page.waitForTimeout(500);
      const later = await (await fetch(new URL(`api/tune/${jobId}`, serverUrl()))).json();
      assert.equal(later.trajectory.length, status.trajectory.length);
      assert.ok(status.trajectory.length < 20 * 15 * 2);
      // the best so far can be applied
      if (status.outcome === "feasible_found") assert.ok(await page.locator("[data-action=tune-apply]").isEnabled());
      assert.deepEqual(problems, []);
    });
  });

  test("the 3D view animates the design on screen and says which controllers it shows", async () => {
    await withPage(async ({ page, problems }) => {
      await openApp(page);
      const initial = await getViz();
      if (initial.port === null) return; // (the embed test checks the message)
      const panel = page.locator("[data-panel=stage3d]");
      try {
        await panel.scrollIntoViewIfNeeded();
        await page.waitForSelector("[data-panel=stage3d][data-viz-design=current]", { timeout: 30_000 });
        const shown = await getViz();
        const wr = Number(await page.locator("[data-param=w_r_rad_s] input[type=number]").inputValue());
        assert.ok(Math.abs(shown.params.w_r_rad_s / (2 * Math.PI) - wr) < 0.01, `view ω_r ${shown.params.w_r_rad_s}`);
        assert.equal(shown.plant, "the stage model");
        const caption = page.locator("[data-viz-caption]");
        assert.match(await caption.innerText(),
          new RegExp(`^Left: ${shown.names[0]}, right: ${shown.names[1]}, with the design on screen \\(its parameters\\) on the stage model`));
        // a committed change of ω_r is sent to the view (while in view), once
        const posted = [];
        page.on("request", (r) => r.url().endsWith("/api/viz") && r.method() === "POST" &&
          posted.push(r.postDataJSON()));
        const input = page.locator("[data-param=w_r_rad_s] input[type=number]");
        await input.fill("300");
        await input.press("Enter");
        await page.waitForFunction(() => document.querySelector("[data-panel=stage3d]").dataset.vizDesign === "current" &&
          !document.querySelector("[data-panel=stage3d]").hasAttribute("data-busy"), null, { timeout: 30_000 });
        const after = await getViz();
        assert.ok(Math.abs(after.params.w_r_rad_s - 2 * Math.PI * 300) < 1e-6, `view ω_r ${after.params.w_r_rad_s}`);
        assert.equal(posted.length, 1, JSON.stringify(posted));
        assert.equal(posted[0].params.w_r_rad_s, after.params.w_r_rad_s);
        assert.deepEqual(problems.filter((p) => !/WebGL|GPU/i.test(p)), []);
      } finally {
        await fetch(new URL("api/viz", serverUrl()), { method: "POST", headers: { "Content-Type": "application/json" },
          body: JSON.stringify({ controllers: initial.controllers, scenario: initial.scenario }) });
      }
    });
  });

  test("export: .json has fs_hz 10000 for CgLp-PI²D; .h and .c download together", async () => {
    await withPage(async ({ page, problems }) => {
      await openApp(page);
      assert.equal(await page.locator("[data-export=controller]").inputValue(), "cglp_pi2d");
      const json = page.waitForEvent("download");
      await page.locator("[data-action=export-json]").click();
      const jsonDownload = await json;
      assert.equal(jsonDownload.suggestedFilename(), "resetlab.json");
      const description = JSON.parse(await readFile(await jsonDownload.path(), "utf8"));
      assert.equal(description.fs_hz, 10000);
      assert.equal(description.controller, "CgLp-PI²D");
      // another controller and sample rate, C files
      await page.locator("[data-export=controller]").selectOption("pid");
      await page.locator("[data-export=fs_hz]").fill("20000");
      const files = [];
      page.on("download", (download) => files.push(download));
      await page.locator("[data-action=export-c]").click();
      await page.waitForFunction(() => document.querySelector("[data-export-status]")?.textContent.includes(".c"));
      await expectCount(() => files.length, 2);
      const names = files.map((d) => d.suggestedFilename()).sort();
      assert.deepEqual(names, ["resetlab.c", "resetlab.h"]);
      const header = await readFile(await files.find((d) => d.suggestedFilename() === "resetlab.h").path(), "utf8");
      assert.match(header, /resetlab/);
      // an invalid sample rate is refused inline
      await page.locator("[data-export=fs_hz]").fill("5");
      await page.locator("[data-action=export-json]").click();
      assert.ok(await page.locator("[data-error-for=export]").isVisible());
      assert.deepEqual(problems, []);
    });
  });

  test("the 3D panel embeds the viser view; the scenario selector sets what it animates", async () => {
    await withPage(async ({ page }) => {
      await openApp(page);
      const initial = await getViz();
      const panel = page.locator("[data-panel=stage3d]");
      await panel.scrollIntoViewIfNeeded();
      if (initial.port === null) {
        assert.match(await panel.innerText(), /3D view not running/);
        return;
      }
      const iframe = panel.locator("iframe");
      await iframe.waitFor({ timeout: 10_000 });
      assert.equal(await iframe.getAttribute("src"), `http://127.0.0.1:${initial.port}/`);
      await page.waitForSelector("[data-panel=stage3d][data-viz-design=current]", { timeout: 30_000 });
      const frame = await (await iframe.elementHandle()).contentFrame();
      await frame.waitForFunction(() => document.title.length > 0 || document.querySelector("canvas") !== null,
        null, { timeout: 30_000 });
      // the server animates the stage while a browser shows it (and only then): its clock in the view's panel runs
      const clock = async () => {
        const text = await frame.getByText(/^t = [0-9.]+ s/).first().innerText({ timeout: 30_000 });
        return Number(text.match(/t = ([0-9.]+) s/)[1]);
      };
      const before = await clock();
      await page.waitForTimeout(1000);
      assert.ok((await clock()) > before, "the 3D view's clock does not advance while it is shown");
      assert.equal(await page.locator("[data-viz=left]").inputValue(), initial.controllers[0]);
      assert.equal(await page.locator("[data-viz=right]").inputValue(), initial.controllers[1]);
      const options = await page.locator("[data-viz=scenario] option").allInnerTexts();
      assert.deepEqual(options, initial.scenarios);
      const other = initial.scenarios.find((s) => s !== initial.scenario);
      try {
        const posted = page.waitForResponse((r) => r.url().endsWith("/api/viz") && r.request().method() === "POST");
        await page.locator("[data-viz=scenario]").selectOption(other);
        assert.equal((await posted).status(), 200);
        assert.equal((await getViz()).scenario, other);
        // the controllers too
        const postedB = page.waitForResponse((r) => r.url().endsWith("/api/viz") && r.request().method() === "POST");
        await page.locator("[data-viz=left]").selectOption("pid");
        await postedB;
        assert.deepEqual((await getViz()).controllers, ["pid", initial.controllers[1]]);
        await page.waitForTimeout(1500); // let the scene draw
        await panel.screenshot({ path: path.join(SCREENSHOT_DIR, "stage3d.png") });
      } finally {
        // leave the shared 3D view as it was
        await fetch(new URL("api/viz", serverUrl()), { method: "POST", headers: { "Content-Type": "application/json" },
          body: JSON.stringify({ controllers: initial.controllers, scenario: initial.scenario }) });
      }
    });
  });

  test("the 3D view is unloaded after 5 s off screen and loads again in view", async () => {
    await withPage(async ({ page }) => {
      await openApp(page);
      if ((await getViz()).port === null) return; // (the previous test checks the message)
      const panel = page.locator("[data-panel=stage3d]");
      const iframe = panel.locator("iframe");
      await panel.scrollIntoViewIfNeeded();
      await iframe.waitFor({ timeout: 10_000 });
      await page.evaluate(() => window.scrollTo(0, 0));
      await page.waitForTimeout(2000);
      assert.equal(await iframe.count(), 1, "a short time off screen keeps the view");
      await page.waitForTimeout(4000); // 5 s off screen in all
      assert.equal(await iframe.count(), 0);
      assert.match(await panel.innerText(), /closed while off screen/);
      await panel.scrollIntoViewIfNeeded();
      await iframe.waitFor({ timeout: 10_000 });
    });
  });

  test("overview: the whole page with badges, a tuning run and the 3D view", async () => {
    await withPage(async ({ page, problems }) => {
      await openApp(page);
      await waitForStability(page);
      await page.locator("[data-tune-input=maxiter]").fill("1");
      await page.locator("[data-tune-input=popsize]").fill("3");
      await page.locator("[data-tune-input=duration_s]").fill("2");
      await page.locator("[data-action=tune-start]").click();
      await page.waitForSelector("[data-panel=tune][data-done]", { timeout: 120_000 });
      await page.locator("[data-panel=stage3d]").scrollIntoViewIfNeeded();
      const iframe = page.locator("[data-panel=stage3d] iframe");
      if (await iframe.count()) {
        const frame = await (await iframe.elementHandle()).contentFrame();
        await frame.waitForFunction(() => document.querySelector("canvas") !== null, null, { timeout: 30_000 });
        await page.waitForTimeout(1500);
      }
      await page.evaluate(() => window.scrollTo(0, 0));
      await waitForDrawn(page, ["analyze", "step", "sine", "noise"]);
      // a viewport as tall as the page (rather than fullPage) so the WebGL iframe and the sticky side panel are drawn
      const height = await page.evaluate(() => document.documentElement.scrollHeight);
      await page.setViewportSize({ width: 1500, height });
      await page.waitForTimeout(2000);
      await waitForDrawn(page, ["analyze", "step", "sine", "noise"]);
      await page.screenshot({ path: path.join(SCREENSHOT_DIR, "overview.png") });
      assert.deepEqual(problems.filter((p) => !/WebGL|GPU/i.test(p)), []);
    });
  });
});

function location(page) {
  return page.url();
}

async function expectCount(read, count, timeoutMs = 10_000) {
  const until = Date.now() + timeoutMs;
  while (read() < count && Date.now() < until) await new Promise((resolve) => setTimeout(resolve, 50));
  assert.equal(read(), count);
}
