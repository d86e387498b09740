// Browser tests of the ResetLab tuning session against a live server: RESETLAB_URL=http://127.0.0.1:8766/
// Run with `npm run test:browser` in frontend/.

import { after, before, describe, test } from "node:test";
import assert from "node:assert/strict";
import path from "node:path";
import {
  chartPixels, dragSlider, drawnAnalysisRevision, launchBrowser, marginText, newPage, openApp, pressSliderThumb,
  SCREENSHOT_DIR, serverUrl, waitForCurrentAnalysis, waitForDrawn, waitForNewAnalysis,
  PRESET_IDS, sharedBrowser,
} from "./helpers.mjs";

const IDS = PRESET_IDS;
const shared = sharedBrowser();
const { withPage } = shared;

const seriesShown = (page, chart) =>
  page.locator(`[data-chart=${chart}]`).getAttribute("data-series-shown").then((text) => text.split(",").filter(Boolean));

describe("ResetLab browser session", () => {
  test("page loads with eight DF curves, margins, time plots and no console errors", async () => {
    await withPage(async ({ page, problems }) => {
      await openApp(page);
      assert.deepEqual(await seriesShown(page, "bode-magnitude"), IDS);
      assert.deepEqual(await seriesShown(page, "bode-phase"), IDS);
      assert.deepEqual(await seriesShown(page, "sensitivity"), IDS);
      assert.deepEqual(await seriesShown(page, "nyquist"), IDS);
      // the harmonic plot shows the six reset controllers, not the linear PID and PI²D
      const harmonic = await seriesShown(page, "harmonic");
      assert.equal(harmonic.length, 6);
      assert.ok(!harmonic.includes("pid") && !harmonic.includes("pi2d"));
      assert.deepEqual(await seriesShown(page, "step"), IDS);
      for (const id of IDS) {
        const pm = Number(await marginText(page, id, "pm"));
        assert.ok(pm > 0 && pm < 90, `${id} phase margin ${pm}`);
        const crossoverHz = Number(await marginText(page, id, "crossover"));
        assert.ok(Math.abs(crossoverHz - 150) < 2, `${id} crossover ${crossoverHz} Hz (normalised to ω_c = 150 Hz)`);
      }
      assert.equal(Number(await marginText(page, "pid", "pm")).toFixed(0), "30"); // the paper's PID design
      // the plots open on 1 Hz – 5 kHz: ω_b (0.01 Hz) lies left of it, its handle shows on the full range
      for (const handle of ["w_i_rad_s", "w_i2_rad_s", "w_r_rad_s"]) {
        assert.ok(await page.locator(`[data-handle=${handle}]`).isVisible(), `handle ${handle}`);
      }
      await page.locator("[data-action=full-range]").click();
      for (const handle of ["w_i_rad_s", "w_i2_rad_s", "w_r_rad_s", "w_b_rad_s"]) {
        assert.ok(await page.locator(`[data-handle=${handle}]`).isVisible(), `handle ${handle} on the full range`);
      }
      await page.locator("[data-action=reset-zoom]").click();
      // overview.png (the whole page) is taken by tools.test.mjs, with a tuning run and the 3D view
      // off-screen cards are not rendered (content-visibility: auto): a viewport as tall as the page shows them all
      const viewport = page.viewportSize();
      const fullHeight = await page.evaluate(() => document.documentElement.scrollHeight);
      await page.setViewportSize({ width: viewport.width, height: fullHeight });
      await page.locator("main").screenshot({ path: path.join(SCREENSHOT_DIR, "plots.png") });
      await page.setViewportSize(viewport);
      assert.deepEqual(problems, []);
    });
  });

  for (const httpOnly of [false, true]) {
    const title = "moving the ω_r slider changes CgLp-PI²D's phase margin and redraws";
    test(httpOnly ? `${title} (no WebSocket: all over HTTP)` : title, async () => {
      await withPage(async ({ page, problems }) => {
        // e.g. behind a proxy that refuses WebSocket upgrades
        if (httpOnly) await page.addInitScript(() => { delete window.WebSocket; });
        const sockets = [];
        const analyzeOverSocket = [];
        const analyzeOverHttp = [];
        page.on("websocket", (socket) => {
          sockets.push(socket.url());
          socket.on("framesent", ({ payload }) => JSON.parse(payload).path === "analyze" && analyzeOverSocket.push(payload));
        });
        page.on("request", (request) => request.url().endsWith("/api/analyze") && analyzeOverHttp.push(request.url()));
        await openApp(page);
        const pmBefore = await marginText(page, "cglp_pi2d", "pm");
        const pidBefore = await marginText(page, "pid", "pm");
        const pixelsBefore = await chartPixels(page, "bode-magnitude");
        const wrBefore = await page.locator("[data-param=w_r_rad_s] input[type=number]").inputValue();
        const revision = await drawnAnalysisRevision(page);
        await dragSlider(page, "[data-param=w_r_rad_s] input[type=range]", -0.12);
        await waitForNewAnalysis(page, revision);
        await waitForDrawn(page, ["analyze", "step", "sine", "noise"]);
        const wrAfter = await page.locator("[data-param=w_r_rad_s] input[type=number]").inputValue();
        assert.notEqual(wrAfter, wrBefore);
        assert.ok(Number(wrAfter) < Number(wrBefore));
        const pmAfter = await marginText(page, "cglp_pi2d", "pm");
        assert.notEqual(pmAfter, pmBefore, "CgLp-PI²D phase margin should follow ω_r");
        assert.equal(await marginText(page, "pid", "pm"), pidBefore, "PID does not depend on ω_r");
        assert.ok(!(await chartPixels(page, "bode-magnitude")).equals(pixelsBefore), "Bode magnitude redrawn");
        assert.match(await page.evaluate(() => location.hash), /w_r_rad_s=/);
        if (httpOnly) assert.ok(sockets.length === 0 && analyzeOverHttp.length >= 2, "analyses over HTTP");
        else assert.ok(sockets.length === 1 && analyzeOverSocket.length >= 1, "the drag's analyses over the live socket");
        assert.deepEqual(problems, []);
      });
    });
  }

  test("while a slider is dragged the time plots follow only when they are on screen", async () => {
    await withPage(async ({ page, problems }) => {
      await openApp(page);
      const slider = "[data-param=w_r_rad_s] input[type=range]";
      const liveTimeDraws = () => page.evaluate(() =>
        window.__resetlabTrace.draws.filter((d) => d.live && (d.channel === "step" || d.channel === "sine")).length);
      const stepTop = async () => (await page.locator("[data-chart=step]").boundingBox()).y;
      const viewportHeight = page.viewportSize().height;
      // the page at its top: the step and sine plots are below the fold
      assert.ok(await stepTop() > viewportHeight);
      let drawn = await liveTimeDraws();
      let revision = await drawnAnalysisRevision(page);
      await dragSlider(page, slider, -0.06, 30);
      await waitForNewAnalysis(page, revision);
      await waitForDrawn(page, ["analyze", "step", "sine", "noise"]);
      assert.equal(await liveTimeDraws(), drawn, "no short-horizon time plots while they are off screen");
      const final = Number(await page.evaluate(() => document.body.dataset.revision));
      assert.ok(Number(await page.evaluate(() => document.body.dataset.drawnStep)) >= final,
        "the release brings the time plots up to date");
      // scrolled into view (the controls stay where they are)
      await page.locator("[data-chart=step]").scrollIntoViewIfNeeded();
      await page.waitForTimeout(300);
      assert.ok(await stepTop() < viewportHeight);
      drawn = await liveTimeDraws();
      revision = await drawnAnalysisRevision(page);
      await dragSlider(page, slider, 0.06, 30);
      await waitForNewAnalysis(page, revision);
      await waitForDrawn(page, ["analyze", "step", "sine", "noise"]);
      assert.ok(await liveTimeDraws() > drawn, "short-horizon time plots follow the drag on screen");
      assert.deepEqual(problems, []);
    });
  });

  test("with the time plots in view a drag simulates only the controller it changes (short horizons prefetched)", async () => {
    // After a committed change the app simulates, in the background, the short horizons a drag of the step and
    // sine plots asks for; an ω_r drag then asks for CgLp-PI²D alone instead of all eight controllers.
    await withPage(async ({ page, problems }) => {
      const simulations = []; // {duration_s, controllers, answered}
      const byId = new Map();
      page.on("websocket", (socket) => {
        socket.on("framesent", ({ payload }) => {
          const message = JSON.parse(payload);
          if (message.path !== "simulate") return;
          const entry = { duration_s: message.body.scenario.duration_s, controllers: message.body.controllers.length,
            answered: false };
          simulations.push(entry);
          byId.set(message.id, entry);
        });
        socket.on("framereceived", ({ payload }) => {
          const entry = byId.get(JSON.parse(payload).id);
          if (entry) entry.answered = true;
        });
      });
      await openApp(page);
      await page.locator("[data-chart=step]").scrollIntoViewIfNeeded();
      await page.waitForTimeout(300);
      const wd = page.locator("[data-param=w_d_rad_s] input[type=number]");
      await wd.fill(String(Number(await wd.inputValue()) * 1.01));
      await wd.press("Enter");
      await waitForDrawn(page, ["analyze", "step", "sine", "noise"]);
      const prefetched = () => simulations.filter((s) => (s.duration_s === 0.05 || s.duration_s === 0.5) &&
        s.controllers === 8 && s.answered);
      for (let i = 0; i < 100 && prefetched().length < 2; i++) await page.waitForTimeout(50);
      assert.equal(prefetched().length, 2, "the short step and sine horizons of all eight, answered");
      const before = simulations.length;
      const revision = await drawnAnalysisRevision(page);
      await dragSlider(page, "[data-param=w_r_rad_s] input[type=range]", 0.05, 20);
      await waitForNewAnalysis(page, revision);
      await waitForDrawn(page, ["analyze", "step", "sine", "noise"]);
      const live = simulations.slice(before).filter((s) => s.duration_s === 0.05 || s.duration_s === 0.5);
      assert.ok(live.length >= 2, `short-horizon simulations during the drag: ${live.length}`);
      assert.deepEqual([...new Set(live.map((s) => s.controllers))], [1], "each for CgLp-PI²D only");
      assert.deepEqual(problems, []);
    });
  });

  test("a drag that ends where it began still ends: busy marks off, full-horizon time plots", async () => {
    // A range input fires no `change` when it is released at its starting value; the pointer's release ends the drag.
    await withPage(async ({ page, problems }) => {
      await openApp(page);
      const slider = "[data-param=w_r_rad_s] input[type=range]";
      const start = await page.locator(slider).inputValue();
      const { x, y } = await pressSliderThumb(page, slider);
      await page.mouse.move(x + 30, y, { steps: 10 });
      await waitForCurrentAnalysis(page);
      assert.notEqual(await page.locator(slider).inputValue(), start, "the drag moved the slider");
      const dragRevision = Number(await page.evaluate(() => document.body.dataset.revision));
      await page.mouse.move(x, y, { steps: 10 });
      await page.mouse.up();
      assert.equal(await page.locator(slider).inputValue(), start, "back where it began");
      await waitForDrawn(page, ["analyze", "step", "sine", "noise"], 15_000); // busy marks off
      const { last, drawnStep } = await page.evaluate(() => ({
        last: window.__resetlabTrace.changes.at(-1), drawnStep: Number(document.body.dataset.drawnStep) }));
      assert.ok(last.revision > dragRevision && !last.live, "the release is announced as the end of the drag");
      assert.ok(drawnStep >= last.revision, "the time plots show the released design");
      assert.equal(await page.locator("[data-chart=bode-magnitude]").getAttribute("data-busy"), null);
      assert.deepEqual(problems, []);
    });
  });

  test("a live drag draws the frequency plots exactly as the full analysis of the same design does", async () => {
    // Live answers carry only the controllers ω_r acts on; the charts keep the other curves' paths, and from the
    // drag's first partial answer on they copy back a bitmap of the plot without CgLp-PI²D and stroke only its
    // curve (ui/charts CurveOverlay). Held still, the drag's last live picture must equal the one the release's
    // full analysis draws from scratch (CgLp-PI²D is the last series, drawn on top either way).
    await withPage(async ({ page, problems }) => {
      await openApp(page);
      const charts = ["bode-magnitude", "bode-phase", "harmonic", "sensitivity", "nyquist"];
      const pixels = () => page.evaluate((keys) =>
        keys.map((key) => document.querySelector(`[data-chart=${key}] canvas`).toDataURL()), charts);
      const drawnLive = () => page.evaluate(() => {
        const last = window.__resetlabTrace.draws.filter((d) => d.channel === "analyze").at(-1);
        return last.live && last.revision === Number(document.body.dataset.revision);
      });
      const overlays = () => page.evaluate((keys) =>
        keys.map((key) => ({ ...window.__resetlabTrace.overlays[key] })), charts);
      const before = await pixels();
      const overlaysBefore = await overlays();
      const { x, y } = await pressSliderThumb(page, "[data-param=w_r_rad_s] input[type=range]");
      await page.mouse.move(x - 30, y, { steps: 15 });
      await waitForCurrentAnalysis(page);
      assert.ok(await drawnLive(), "the last draw is the live answer of the current position");
      const live = await pixels();
      const overlaysLive = await overlays();
      const revision = await drawnAnalysisRevision(page);
      await page.mouse.up();
      await waitForNewAnalysis(page, revision);
      await waitForDrawn(page, ["analyze", "step", "sine", "noise"]);
      const committed = await pixels();
      charts.forEach((key, i) => {
        assert.notEqual(live[i], before[i], `${key}: the drag redrew it`);
        assert.equal(live[i], committed[i], `${key}: live picture = full analysis picture`);
        assert.ok(overlaysLive[i].overBase > overlaysBefore[i].overBase, `${key}: drag steps drawn over the base`);
      });
      assert.deepEqual(problems, []);
    });
  });

  test("a drag back over positions it has visited is drawn without asking the server again", async () => {
    // Back on the value the plots show while the next answer is on its way (a quick reversal): until 2026-12-13
    // that asked for all eight controllers over HTTP, a 12–27 ms request and a 0.5 MB answer at every turn of a drag. Back on a value
    // answered earlier in the drag: the answer is remembered.
    await withPage(async ({ page, problems }) => {
      const analyzeOverSocket = [];
      const analyzeOverHttp = [];
      let held = null; // while an array, the server's answers wait in it
      let release = () => undefined;
      await page.routeWebSocket(/\/api\/live$/, (socket) => {
        const server = socket.connectToServer();
        socket.onMessage((message) => {
          const { path: route, body } = JSON.parse(message);
          if (route === "analyze") analyzeOverSocket.push(JSON.stringify(body));
          server.send(message);
        });
        server.onMessage((message) => (held ? held.push(message) : socket.send(message)));
        release = () => {
          for (const message of held) socket.send(message);
          held = null;
        };
      });
      page.on("request", (request) => request.url().endsWith("/api/analyze") && analyzeOverHttp.push(request.url()));
      await openApp(page);
      const value = () => page.locator("[data-param=w_r_rad_s] input[type=number]").inputValue();
      const pixels = () => page.evaluate(() => document.querySelector("[data-chart=bode-phase] canvas").toDataURL());
      const { x, y } = await pressSliderThumb(page, "[data-param=w_r_rad_s] input[type=range]");
      const moveTo = async (dxPx) => {
        await page.mouse.move(x + dxPx, y);
        await waitForCurrentAnalysis(page);
      };
      await moveTo(-8); // (this step teaches the app which controllers ω_r enters)
      await moveTo(-16);
      const [shownValue, shownPixels, httpBefore] = [await value(), await pixels(), analyzeOverHttp.length];
      held = [];
      await page.mouse.move(x - 24, y);
      await page.waitForFunction(() => document.getElementById("busy").hasAttribute("data-busy"));
      await page.mouse.move(x - 16, y);
      assert.equal(await value(), shownValue, "back on the value the plots show");
      await page.waitForTimeout(200);
      release();
      await waitForCurrentAnalysis(page);
      assert.equal(await pixels(), shownPixels, "drawn as it was at that value");
      await moveTo(-24); // answered while held, and remembered
      await moveTo(-16);
      assert.equal(await pixels(), shownPixels);
      await page.waitForTimeout(200); // (Playwright reports sent frames asynchronously)
      assert.equal(analyzeOverHttp.length, httpBefore, "no analysis over HTTP");
      assert.equal(new Set(analyzeOverSocket).size, analyzeOverSocket.length, "no analysis asked for twice");
      assert.equal(analyzeOverSocket.length, 2, "only the new positions (-16, -24 px) were sent");
      const revision = await drawnAnalysisRevision(page);
      await page.mouse.up();
      await waitForNewAnalysis(page, revision);
      assert.deepEqual(problems, []);
    });
  });

  test("dragging the ω_r handle on the Bode plot changes ω_r and CgLp-PI²D's phase margin", async () => {
    await withPage(async ({ page, problems }) => {
      await openApp(page);
      const pmBefore = await marginText(page, "cglp_pi2d", "pm");
      const wrBefore = Number(await page.evaluate(() => new URLSearchParams(location.hash.slice(1)).get("w_r_rad_s")));
      const pixelsBefore = await chartPixels(page, "bode-magnitude");
      const revision = await drawnAnalysisRevision(page);
      const handle = page.locator("[data-handle=w_r_rad_s]");
      const box = await handle.boundingBox();
      const x = box.x + box.width / 2;
      const y = box.y + box.height / 2;
      const cursorsShown = () => page.evaluate(() => [...document.querySelectorAll("[data-chart] .u-cursor-x")]
        .filter((line) => !line.style.transform.startsWith("translate(-10px")).length);
      await page.mouse.move(x - 30, y + 40); // across the plot to the handle: the synced cursors follow
      assert.ok(await cursorsShown() >= 5, "the cursor is on the frequency plots");
      await page.mouse.move(x, y);
      await page.mouse.down();
      await page.mouse.move(x + 40, y, { steps: 10 });
      assert.equal(await cursorsShown(), 0, "grabbing a handle hides the (stale) cursors");
      await page.mouse.up();
      await waitForNewAnalysis(page, revision);
      await waitForDrawn(page, ["analyze", "step", "sine", "noise"]);
      const wrAfter = Number(await page.evaluate(() => new URLSearchParams(location.hash.slice(1)).get("w_r_rad_s")));
      assert.ok(wrAfter > wrBefore * 1.1, `ω_r should grow when dragged right: ${wrBefore} → ${wrAfter}`);
      const shown = Number(await page.locator("[data-param=w_r_rad_s] input[type=number]").inputValue());
      assert.ok(Math.abs(shown - wrAfter / (2 * Math.PI)) / shown < 1e-3, "numeric entry follows the handle (Hz)");
      assert.notEqual(await marginText(page, "cglp_pi2d", "pm"), pmBefore);
      assert.ok(!(await chartPixels(page, "bode-magnitude")).equals(pixelsBefore));
      const boxAfter = await handle.boundingBox();
      assert.ok(boxAfter.x > box.x + 20, "the handle moved with the pointer");
      // keyboard: the handle is focusable and arrow keys move it
      await handle.focus();
      const revisionKey = await drawnAnalysisRevision(page);
      await page.keyboard.press("PageDown");
      await waitForNewAnalysis(page, revisionKey);
      const wrKey = Number(await page.evaluate(() => new URLSearchParams(location.hash.slice(1)).get("w_r_rad_s")));
      assert.ok(Math.abs(wrKey / wrAfter - Math.pow(10, -0.1)) < 1e-3, `PageDown is −0.1 decade: ${wrAfter} → ${wrKey}`);
      // Shift: a fine step, 1/1000 decade
      const revisionFine = await drawnAnalysisRevision(page);
      await page.keyboard.press("Shift+ArrowLeft");
      await waitForNewAnalysis(page, revisionFine);
      const wrFine = Number(await page.evaluate(() => new URLSearchParams(location.hash.slice(1)).get("w_r_rad_s")));
      assert.ok(Math.abs(wrFine / wrKey - Math.pow(10, -0.001)) < 1e-5, `Shift+← is −0.001 decade: ${wrKey} → ${wrFine}`);
      await page.locator("[data-chart=bode-magnitude]").screenshot({ path: path.join(SCREENSHOT_DIR, "bode-handles.png") });
      assert.deepEqual(problems, []);
    });
  });

  test("toggling a controller hides its curve everywhere", async () => {
    await withPage(async ({ page, problems }) => {
      await openApp(page);
      const pixelsBefore = await chartPixels(page, "bode-magnitude");
      await page.locator("[data-toggle=pid]").uncheck();
      await page.waitForFunction(() => !document.querySelector("[data-chart=bode-magnitude]").dataset.seriesShown.split(",").includes("pid"));
      for (const chart of ["bode-magnitude", "bode-phase", "sensitivity", "nyquist", "step", "sine-error", "cpsd"]) {
        assert.deepEqual(await seriesShown(page, chart), IDS.filter((id) => id !== "pid"), chart);
      }
      assert.ok(!(await chartPixels(page, "bode-magnitude")).equals(pixelsBefore), "curve removed from the canvas");
      assert.equal(await page.locator("[data-controller=pid][data-hidden]").count(), 1, "margins row dimmed");
      assert.match(await page.evaluate(() => location.hash), /show=pi2d,/);
      await page.locator("[data-toggle=pid]").check();
      await page.waitForFunction(() => document.querySelector("[data-chart=bode-magnitude]").dataset.seriesShown.split(",").includes("pid"));
      assert.deepEqual(problems, []);
    });
  });

  test("an invalid entry shows an inline error next to its control and the app keeps working", async () => {
    await withPage(async ({ page, problems }) => {
      await openApp(page);
      const kp = page.locator("[data-param=k_p] input[type=number]");
      const error = page.locator("[data-param=k_p] .param-error");
      for (const bad of ["-1", "0"]) {
        await kp.fill(bad);
        await kp.press("Enter");
        await error.waitFor({ state: "visible" });
        assert.match(await error.innerText(), /k_p/);
        assert.equal(await kp.getAttribute("aria-invalid"), "true");
      }
      await page.locator("div[data-param=k_p]").screenshot({ path: path.join(SCREENSHOT_DIR, "inline-error.png") });
      assert.match(await page.evaluate(() => location.hash), /k_p=3\.49/, "the invalid value is not applied");
      // a valid value clears the error and updates the analysis
      const revision = await drawnAnalysisRevision(page);
      await kp.fill("4");
      await kp.press("Enter");
      await waitForNewAnalysis(page, revision);
      assert.ok(await error.isHidden());
      assert.deepEqual(problems, []);
    });
  });

  test("a 422 from the API (custom plant) is shown inline next to the plant and the app recovers", async () => {
    await withPage(async ({ page, problems }) => {
      await openApp(page);
      await page.locator("[data-plant-kind=tf]").check();
      await page.locator("[data-plant=num]").fill("1, 2, 3");
      await page.locator("[data-plant=den]").fill("1, 1");
      await page.locator("[data-plant-apply=tf]").click();
      const plantError = page.locator("[data-error-for=plant]");
      await plantError.waitFor({ state: "visible", timeout: 30_000 });
      assert.ok((await plantError.innerText()).length > 5);
      // back to the stage model: the error goes, the plots come back
      const revision = await drawnAnalysisRevision(page);
      await page.locator("[data-plant-kind=stage]").check();
      await waitForNewAnalysis(page, revision);
      assert.ok(await plantError.isHidden());
      assert.deepEqual(await seriesShown(page, "bode-magnitude"), IDS);
      // the browser logs the failed HTTP request itself; nothing else may be logged
      assert.deepEqual(problems.filter((p) => !/status of 422/.test(p)), []);
    });
  });

  test("a measured FRF plant disables the time-domain plots with a reason", async () => {
    await withPage(async ({ page, problems }) => {
      await openApp(page);
      const lines = ["freq_hz,mag_db,phase_deg"];
      for (let i = 0; i <= 200; i++) {
        const freqHz = 10 ** (-1 + (5 * i) / 200);
        const w = 2 * Math.PI * freqHz;
        const wn = 83.574;
        // K/(s² + 2ζω_n s + ω_n²) with a delay, as a synthetic measurement
        const re = wn * wn - w * w;
        const im = 2 * 0.02 * wn * w;
        const magDb = 20 * Math.log10(5.05e4 / Math.hypot(re, im));
        const phaseDeg = (-Math.atan2(im, re) - w * 4.848e-4) * (180 / Math.PI);
        lines.push(`${freqHz},${magDb},${phaseDeg}`);
      }
      const revision = await drawnAnalysisRevision(page);
      await page.locator("[data-plant-kind=frd]").check();
      await page.locator("[data-plant=frf-file]").setInputFiles({
        name: "stage.csv", mimeType: "text/csv", buffer: Buffer.from(lines.join("\n")),
      });
      await waitForNewAnalysis(page, revision);
      const message = page.locator("[data-chart=step] .chart-message");
      assert.ok(await message.isVisible());
      assert.match(await message.innerText(), /measured FRF has no time-domain model/);
      assert.deepEqual(await seriesShown(page, "bode-magnitude"), IDS);
      await page.screenshot({ path: path.join(SCREENSHOT_DIR, "frf-plant.png"), fullPage: false });
      assert.deepEqual(problems, []);
    });
  });

  test("the URL hash holds the design: reload and a fresh page restore it", async () => {
    await withPage(async ({ page, problems }) => {
      await openApp(page);
      const wr = page.locator("[data-param=w_r_rad_s] input[type=number]");
      let revision = await drawnAnalysisRevision(page);
      await wr.fill("250"); // Hz (the default display unit)
      await wr.press("Enter");
      await waitForNewAnalysis(page, revision);
      await page.locator("[data-toggle=c_hpf]").uncheck();
      await page.locator("label[for=units-rad_s]").click();
      revision = await drawnAnalysisRevision(page);
      await page.locator("[data-harmonic]").selectOption("5");
      await waitForNewAnalysis(page, revision);
      await waitForDrawn(page, ["analyze", "step", "sine", "noise"]);
      const hash = await page.evaluate(() => location.hash);
      assert.match(hash, /w_r_rad_s=1570\.79/);
      assert.match(hash, /units=rad_s/);
      assert.match(hash, /n=5/);
      const pm = await marginText(page, "cglp_pi2d", "pm");

      const check = async (target) => {
        assert.equal(await target.evaluate(() => location.hash), hash);
        const shownRadS = Number(await target.locator("[data-param=w_r_rad_s] input[type=number]").inputValue());
        assert.ok(Math.abs(shownRadS - 2 * Math.PI * 250) < 0.01, `ω_r restored in rad/s: ${shownRadS}`);
        assert.equal(await target.locator("[data-toggle=c_hpf]").isChecked(), false);
        assert.equal(await target.locator("[data-units=rad_s]").isChecked(), true);
        assert.equal(await target.locator("[data-harmonic]").inputValue(), "5");
        assert.equal(await marginText(target, "cglp_pi2d", "pm"), pm);
        assert.ok(!(await seriesShown(target, "bode-magnitude")).includes("c_hpf"));
      };
      await page.reload();
      await waitForDrawn(page, ["analyze", "step", "sine", "noise"]);
      await check(page);

      const fresh = await newPage(shared.browser);
      try {
        await openApp(fresh.page, hash);
        await check(fresh.page);
        assert.deepEqual(fresh.problems, []);
      } finally {
        await fresh.context.close();
      }
      // "paper defaults" resets the parameters (not the view)
      revision = await drawnAnalysisRevision(page);
      await page.locator("[data-action=defaults]").click();
      await waitForNewAnalysis(page, revision);
      assert.match(await page.evaluate(() => location.hash), /w_r_rad_s=1317&/);
      assert.deepEqual(problems, []);
    });
  });

  test("a garbage hash falls back to the defaults with a notice", async () => {
    await withPage(async ({ page, problems }) => {
      await openApp(page, "#k_p=banana&units=furlongs&n=4&show=pid,nobody");
      assert.equal(await page.locator("[data-param=k_p] input[type=number]").inputValue(), "3.49");
      assert.equal(await page.locator("[data-units=hz]").isChecked(), true);
      assert.deepEqual(await seriesShown(page, "bode-magnitude"), ["pid"]);
      assert.ok(await page.locator("#notice").isVisible());
      assert.deepEqual(problems, []);
    });
  });

  test("design JSON, CSV and PNG exports download", async () => {
    await withPage(async ({ page, problems }) => {
      await openApp(page);
      const save = page.waitForEvent("download");
      await page.locator("[data-action=save]").click();
      const designFile = await (await save).path();
      const csv = page.waitForEvent("download");
      await page.locator("[data-action=export-csv]").click();
      const csvDownload = await csv;
      assert.equal(csvDownload.suggestedFilename(), "resetlab-curves.csv");
      const { readFile } = await import("node:fs/promises");
      const csvText = await readFile(await csvDownload.path(), "utf8");
      const [header, ...rows] = csvText.trim().split("\n");
      assert.match(header, /^freq_hz,w_rad_s,pid_loop_mag_db,/);
      assert.ok(rows.length > 100);
      const png = page.waitForEvent("download");
      await page.locator("[data-export-png=bode-magnitude]").click();
      const pngBytes = await readFile(await (await png).path());
      assert.equal(pngBytes.subarray(1, 4).toString(), "PNG");
      // load the saved design after changing something: the change is undone
      const revision = await drawnAnalysisRevision(page);
      const kp = page.locator("[data-param=k_p] input[type=number]");
      await kp.fill("5");
      await kp.press("Enter");
      await waitForNewAnalysis(page, revision);
      await page.locator("#load-design").setInputFiles(designFile);
      await page.waitForFunction(() => document.querySelector("[data-param=k_p] input[type=number]").value === "3.49");
      assert.deepEqual(problems, []);
    });
  });
});
