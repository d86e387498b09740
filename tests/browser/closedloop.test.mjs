// Browser tests of the closed-loop (pseudo-sensitivity) plot, its check against simulation, and the CgLp design
// helper, against a live server: RESETLAB_URL=http://127.0.0.1:8766/ (run with `npm run test:browser`).

import { after, before, describe, test } from "node:test";
import assert from "node:assert/strict";
import path from "node:path";
import {
  dragSlider, drawnAnalysisRevision, launchBrowser, marginText, newPage, openApp, SCREENSHOT_DIR, serverUrl, waitForNewAnalysis,
  PRESET_IDS, sharedBrowser,
} from "./helpers.mjs";

const RESET_IDS = ["picid", "c_iblpf", "c_ibhpf", "c_lpf", "c_hpf", "cglp_pi2d"];
const { withPage } = sharedBrowser();

const seriesShown = (page) => page.locator("[data-plot=pseudo_sensitivity] [data-chart=pseudo-sensitivity]")
  .getAttribute("data-series-shown").then((text) => (text ?? "").split(",").filter(Boolean));

describe("closed-loop harmonics and design helper", () => {
  test("the pseudo-sensitivity plot shows S∞ and the DF sensitivity of the reset controllers", async () => {
    await withPage(async ({ page, problems }) => {
      await openApp(page);
      const panel = page.locator("[data-plot=pseudo_sensitivity]");
      await panel.waitFor({ state: "visible" });
      const shown = await seriesShown(page);
      for (const id of RESET_IDS) {
        assert.ok(shown.includes(id), `S∞ curve of ${id}: ${shown}`);
        assert.ok(shown.includes(`${id}~df`), `DF curve of ${id}`);
      }
      assert.match(await panel.locator("h3").innerText(), /pseudo-sensitivity S∞ \(HOSIDF\) vs DF sensitivity/);
      assert.match(await page.locator("[data-chart=sensitivity] h3").innerText(), /first-harmonic approximation/);
      assert.match(await panel.locator("[data-closed-loop-assumption]").innerText(), /Assumption: .*reset/i);
      // it sits right after the DF sensitivity plot
      const order = await page.evaluate(() => [...document.querySelector("[data-chart=sensitivity]").parentElement.children]
        .map((node) => node.dataset.chart ?? node.dataset.plot));
      assert.equal(order[order.indexOf("sensitivity") + 1], "pseudo_sensitivity");
      // the disturbance toggle redraws the same controllers for a plant-input disturbance
      await panel.locator("[data-closed-loop-target]").selectOption("disturbance");
      assert.match(await panel.locator("h3").innerText(), /disturbance/);
      assert.ok((await seriesShown(page)).includes("cglp_pi2d"));
      // hiding a controller hides its two curves
      await page.locator("[data-toggle=c_hpf]").uncheck();
      await page.waitForFunction(() => !document.querySelector("[data-chart=pseudo-sensitivity]").dataset.seriesShown
        .split(",").some((id) => id.startsWith("c_hpf")));
      await panel.locator("[data-closed-loop-target]").selectOption("reference");
      await panel.screenshot({ path: path.join(SCREENSHOT_DIR, "pseudo-sensitivity.png") });
      assert.deepEqual(problems, []);
    });
  });

  test("after a release the simulated curves appear, PI(CI)D's band below 50 Hz is shaded, hover shows resets", async () => {
    await withPage(async ({ page, problems }) => {
      await openApp(page);
      const card = page.locator("[data-chart=pseudo-sensitivity]");
      // two controllers keep the sweeps short; the others' curves are not asked for
      for (const id of PRESET_IDS.filter((id) => id !== "picid" && id !== "cglp_pi2d")) {
        await page.locator(`[data-toggle=${id}]`).uncheck();
      }
      const revision = await drawnAnalysisRevision(page);
      const sentBefore = await page.evaluate(() => window.__resetlabTrace.sweeps.length);
      await dragSlider(page, "[data-param=k_p] input[type=range]", 0.04);
      await waitForNewAnalysis(page, revision);
      const kp = await page.locator("[data-param=k_p] input[type=number]").inputValue();
      await page.waitForFunction(() => {
        const chart = document.querySelector("[data-chart=pseudo-sensitivity]");
        return !chart.hasAttribute("data-simulating") &&
          chart.dataset.simulatedShown === "picid,cglp_pi2d" && document.querySelectorAll("[data-reset-band]").length > 0;
      }, null, { timeout: 120_000 });
      const sweeps = await page.evaluate((from) => window.__resetlabTrace.sweeps.slice(from), sentBefore);
      assert.ok(sweeps.length > 0, "the release asked for the simulated curves");
      assert.deepEqual(sweeps.filter((s) => s.dragging), [], "no simulated curve is asked for during a drag");
      assert.ok(sweeps.every((s) => s.controller === "picid" || s.controller === "cglp_pi2d"), "only the shown ones");
      assert.equal(await page.locator("[data-param=k_p] input[type=number]").inputValue(), kp);
      // PI(CI)D resets far more than twice per period below 50 Hz: shaded from 1 Hz to beyond 40 Hz
      const bands = await page.locator("[data-reset-band][data-controller=picid]").evaluateAll((nodes) =>
        nodes.map((node) => [Number(node.dataset.fromHz), Number(node.dataset.toHz)]));
      assert.ok(bands.some(([from, to]) => from <= 1.5 && to >= 40 && to < 200), `PI(CI)D bands ${JSON.stringify(bands)}`);
      assert.match(await page.locator("[data-reset-bands]").innerText(), /resets ≠ 2 times per period/);
      // hovering 10 Hz (4 of the axis' 7 decades from 1 mHz) shows PI(CI)D's resets per period there
      await card.evaluate((node) => node.scrollIntoView({ block: "center" }));
      const over = await card.locator(".u-over").boundingBox();
      await page.mouse.move(over.x + over.width * 4 / 7, over.y + over.height / 2);
      const entry = page.locator("[data-closed-loop-hover] [data-hover-controller=picid]");
      await entry.waitFor();
      const freq = Number(await entry.getAttribute("data-freq-hz"));
      assert.ok(freq > 7 && freq < 14, `hover at ${freq} Hz`);
      assert.ok(Number(await entry.getAttribute("data-resets-per-period")) > 4);
      assert.match(await entry.innerText(), /resets\/period, simulated .* dB vs predicted .* dB/);
      assert.match(await page.locator("[data-closed-loop-hover]").innerText(), /PI\(CI\)D: /);
      const shot = await page.locator("[data-plot=pseudo_sensitivity]").boundingBox(); // in view, still hovered
      await page.screenshot({ path: path.join(SCREENSHOT_DIR, "closed-loop-simulated.png"), clip: shot });
      // the same design again: nothing new is asked for
      const sent = await page.evaluate(() => window.__resetlabTrace.sweeps.length);
      await page.locator("[data-toggle=cglp_pi2d]").uncheck();
      await page.locator("[data-toggle=cglp_pi2d]").check();
      await page.waitForFunction(() => document.querySelector("[data-chart=pseudo-sensitivity]").dataset.simulatedShown ===
        "picid,cglp_pi2d");
      assert.equal(await page.evaluate(() => window.__resetlabTrace.sweeps.length), sent);
      assert.deepEqual(problems, []);
    });
  });

  test("the vibration matrix marks the cells the model gets more than 3× off the measurement, the reason on hover", async () => {
    await withPage(async ({ page, problems }) => {
      await openApp(page);
      await page.locator("[data-action=run-table]").click();
      await page.waitForFunction(() => /done in/.test(document.querySelector("[data-table-status]").textContent), null,
        { timeout: 120_000 });
      const flagged = page.locator("[data-table=vibration] td[data-source=predicted][data-flag]");
      assert.ok(await flagged.count() > 0, "some cells are flagged");
      for (const cell of await flagged.all()) {
        const flag = await cell.getAttribute("data-flag");
        assert.match(flag, /measured/);
        assert.ok((await cell.getAttribute("title")).includes(flag), "the reason is the cell's title");
        assert.match(await cell.getAttribute("class"), /flagged/);
      }
      assert.equal(await page.locator("[data-table=vibration] td.flagged:not([data-flag])").count(), 0);
      assert.match(await page.locator("[data-table=vibration] caption").innerText(), /more than 3×/);
      const first = flagged.first();
      await first.scrollIntoViewIfNeeded();
      await page.locator("[data-table=vibration]").screenshot({ path: path.join(SCREENSHOT_DIR, "vibration-flags.png") });
      assert.deepEqual(problems, []);
    });
  });

  test("check against simulation fills the table; CgLp-PI²D deviates by less than 1 dB", async () => {
    await withPage(async ({ page, problems }) => {
      await openApp(page);
      const panel = page.locator("[data-plot=pseudo_sensitivity]");
      await panel.locator("[data-check-input=freq_hz]").fill("150, 300");
      await panel.locator("[data-action=closed-loop-check]").click();
      const rows = page.locator("[data-check-controller]");
      await page.waitForFunction(() => document.querySelectorAll("[data-check-controller]").length > 0, null,
        { timeout: 60_000 });
      // one row per visible reset controller and frequency, none for the linear PID and PI²D
      assert.equal(await rows.count(), RESET_IDS.length * 2);
      assert.equal(await page.locator("[data-check-controller=pid], [data-check-controller=pi2d]").count(), 0);
      for (const id of RESET_IDS) {
        for (const freq of ["150", "300"]) {
          const text = await page.locator(`[data-check-controller=${id}][data-freq="${freq}"] [data-metric=deviation_db]`).innerText();
          assert.ok(Number.isFinite(Number(text)), `${id} at ${freq} Hz: deviation ${text}`);
        }
      }
      for (const freq of ["150", "300"]) {
        const deviation = Number(await page.locator(
          `[data-check-controller=cglp_pi2d][data-freq="${freq}"] [data-metric=deviation_db]`).innerText());
        assert.ok(Math.abs(deviation) < 1, `CgLp-PI²D at ${freq} Hz deviates ${deviation} dB`);
      }
      // a row the HOSIDF assumption does not hold for is flagged in red
      const flagged = page.locator("[data-check-controller][data-resets-as-assumed=false] [data-metric=flag].warning");
      const unflagged = page.locator("[data-check-controller][data-resets-as-assumed=true] [data-metric=flag].warning");
      assert.equal(await unflagged.count(), 0);
      for (const cell of await flagged.all()) assert.match(await cell.innerText(), /≠ 2 resets\/period|unstable/);
      assert.ok(await page.locator("#busy:not([data-busy])").count());
      await panel.screenshot({ path: path.join(SCREENSHOT_DIR, "closed-loop-check.png") });

      // an invalid list is refused inline, without a request
      await panel.locator("[data-check-input=freq_hz]").fill("150, fast");
      await panel.locator("[data-action=closed-loop-check]").click();
      const error = panel.locator("[data-error-for=closed-loop-check]");
      await error.waitFor({ state: "visible" });
      assert.match(await error.innerText(), /fast/);
      // a design change marks the check stale
      const revision = await drawnAnalysisRevision(page);
      const wr = page.locator("[data-param=w_r_rad_s] input[type=number]");
      await wr.fill("300");
      await wr.press("Enter");
      await waitForNewAnalysis(page, revision);
      assert.match(await page.locator("[data-table=closed-loop-check] caption").innerText(), /design changed/);
      assert.deepEqual(problems, []);
    });
  });

  test("the design helper solves ω_r for a target lead and apply updates ω_r and CgLp-PI²D's PM", async () => {
    await withPage(async ({ page, problems }) => {
      await openApp(page);
      const wr = page.locator("[data-param=w_r_rad_s] input[type=number]");
      const wrBefore = Number(await wr.inputValue());
      const pmBefore = await marginText(page, "cglp_pi2d", "pm");
      const pidBefore = await marginText(page, "pid", "pm");
      await page.locator("[data-design=target_lead_deg]").fill("11");
      await page.locator("select[data-design=solve_for]").selectOption("w_r_rad_s");
      await page.locator("[data-action=design-solve]").click();
      const value = page.locator("[data-design-result=value]");
      await page.waitForFunction(() => {
        const text = document.querySelector("[data-design-result=value]")?.textContent ?? "—";
        return text !== "—" && Number.isFinite(Number(text));
      }, null, { timeout: 30_000 });
      const solvedHz = Number(await value.innerText());
      const lead = Number(await page.locator("[data-design-result=lead_deg]").innerText());
      const pmSolved = Number(await page.locator("[data-design-result=phase_margin_deg]").innerText());
      assert.ok(Math.abs(lead - 11) < 0.1, `achieved lead ${lead}°`);
      assert.ok(pmSolved > 0 && pmSolved < 90, `PM ${pmSolved}°`);
      assert.ok(Math.abs(solvedHz - wrBefore) > 1, `solved ω_r ${solvedHz} Hz differs from ${wrBefore} Hz`);
      await page.locator("[data-design-helper], .design-helper").first()
        .screenshot({ path: path.join(SCREENSHOT_DIR, "design-helper.png") });

      const revision = await drawnAnalysisRevision(page);
      await page.locator("[data-action=design-apply]").click();
      await waitForNewAnalysis(page, revision);
      const wrAfter = Number(await wr.inputValue());
      assert.ok(Math.abs(wrAfter - solvedHz) / solvedHz < 1e-3, `ω_r entry ${wrAfter} Hz = solved ${solvedHz} Hz`);
      const pmAfter = await marginText(page, "cglp_pi2d", "pm");
      assert.notEqual(pmAfter, pmBefore, "CgLp-PI²D phase margin follows the applied ω_r");
      assert.ok(Math.abs(Number(pmAfter) - pmSolved) < 0.5, `margins table PM ${pmAfter}° vs design helper ${pmSolved}°`);
      assert.equal(await marginText(page, "pid", "pm"), pidBefore);
      const wrHash = Number(await page.evaluate(() => new URLSearchParams(location.hash.slice(1)).get("w_r_rad_s")));
      assert.ok(Math.abs(wrHash / (2 * Math.PI * solvedHz) - 1) < 1e-3, `URL hash holds the solved ω_r: ${wrHash} rad/s`);
      assert.ok(await page.locator("[data-action=design-apply]").isDisabled(), "applied: nothing left to apply");

      // a target that cannot be reached: the 422 is shown next to the field
      await page.locator("[data-design=target_lead_deg]").fill("80");
      await page.locator("select[data-design=solve_for]").selectOption("gamma");
      await page.locator("[data-action=design-solve]").click();
      const error = page.locator("[data-error-for=design]");
      await error.waitFor({ state: "visible", timeout: 30_000 });
      assert.match(await error.innerText(), /not reachable|reach/i);
      assert.equal(await page.locator("[data-design=target_lead_deg]").getAttribute("aria-invalid"), "true");
      assert.deepEqual(problems.filter((p) => !/status of 422/.test(p)), []);
    });
  });
});
