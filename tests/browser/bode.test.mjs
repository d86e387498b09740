// Browser tests of the Bode plots' margins strip, focus (range, box zoom, reset, solo), reference ghost, anchored
// phase and picture export, against a live server: RESETLAB_URL=http://127.0.0.1:8766/

import { describe, test } from "node:test";
import assert from "node:assert/strict";
import { readFile } from "node:fs/promises";
import path from "node:path";
import {
  chartPixels, drawnAnalysisRevision, openApp, pressSliderThumb, PRESET_IDS, SCREENSHOT_DIR, sharedBrowser,
  waitForCurrentAnalysis, waitForDrawn, waitForNewAnalysis,
} from "./helpers.mjs";

const { withPage } = sharedBrowser();

const liveMetric = (page, controller, metric) =>
  page.locator(`[data-live-metric="${metric}"][data-controller="${controller}"]`).innerText();
const xRange = async (page, chart) => {
  const card = page.locator(`[data-chart=${chart}]`);
  return [Number(await card.getAttribute("data-x-min")), Number(await card.getAttribute("data-x-max"))];
};
const near = (value, expected, relative) => Math.abs(value - expected) <= relative * expected;

/** Rows of a CSV text as objects by header (empty cells as null). */
function parseCsv(text) {
  const [header, ...lines] = text.trim().split("\n");
  const names = header.split(",");
  return lines.map((line) => Object.fromEntries(line.split(",").map((cell, i) => [names[i], cell === "" ? null : Number(cell)])));
}

async function downloadCsv(page) {
  const download = page.waitForEvent("download");
  await page.locator("[data-action=export-csv]").click();
  return readFile(await (await download).path(), "utf8");
}

describe("Bode plots: margins where the eye is, focus, phase, output", () => {
  test("the live PM readout changes while the pointer is still down on the ω_r slider", async () => {
    await withPage(async ({ page, problems }) => {
      await openApp(page);
      const pmBefore = await liveMetric(page, "cglp_pi2d", "pm");
      assert.match(pmBefore, /^-?\d+\.\d°$/);
      assert.equal(Number(pmBefore.slice(0, -1)).toFixed(0),
        Number(await page.locator("[data-table=margins] [data-controller=cglp_pi2d] [data-metric=pm]").innerText()).toFixed(0),
        "the strip agrees with the margins table");
      const pidBefore = await liveMetric(page, "pid", "pm");
      const { x, y } = await pressSliderThumb(page, "[data-param=w_r_rad_s] input[type=range]");
      await page.mouse.move(x - 40, y, { steps: 8 });
      await waitForCurrentAnalysis(page);
      const pmDuring = await liveMetric(page, "cglp_pi2d", "pm");
      const crossoverDuring = await liveMetric(page, "cglp_pi2d", "crossover");
      const drawnLive = await page.evaluate(() =>
        window.__resetlabTrace.draws.filter((d) => d.channel === "analyze").at(-1).live);
      assert.ok(drawnLive, "the last draw is a live (drag-step) answer");
      assert.notEqual(pmDuring, pmBefore, "the PM readout moved during the drag");
      assert.equal(await liveMetric(page, "pid", "pm"), pidBefore, "PID does not depend on ω_r");
      assert.match(crossoverDuring, /^\d+(\.\d+)? Hz$/);
      assert.equal(await page.locator("[data-table=live-margins]").evaluate((t) => getComputedStyle(t).opacity), "1",
        "not greyed out while dragging");
      const revision = await drawnAnalysisRevision(page);
      await page.mouse.up();
      await waitForNewAnalysis(page, revision);
      await waitForDrawn(page, ["analyze", "step", "sine", "noise"]);
      for (const metric of ["crossover", "pm", "gm", "peak_s"]) {
        for (const id of PRESET_IDS) assert.doesNotMatch(await liveMetric(page, id, metric), /NaN|undefined/);
      }
      assert.deepEqual(problems, []);
    });
  });

  test("custom plant 1e4/(s² + 10 s), 0.5 ms delay: the exported loop phase at crossover lies in (−360°, 0°]", async () => {
    await withPage(async ({ page, problems }) => {
      await openApp(page, "#n=5");
      const revision = await drawnAnalysisRevision(page);
      await page.locator("[data-plant-kind=tf]").check();
      await page.locator("[data-plant=num]").fill("1e4");
      await page.locator("[data-plant=den]").fill("1, 10, 0");
      await page.locator("[data-plant=delay_s]").fill("0.0005");
      await page.locator("[data-plant-apply=tf]").click();
      await waitForNewAnalysis(page, revision);
      await waitForDrawn(page, ["analyze"]);
      const rows = parseCsv(await downloadCsv(page));
      for (const id of PRESET_IDS) {
        const mag = rows.map((row) => row[`${id}_loop_mag_db`]);
        const phase = rows.map((row) => row[`${id}_loop_phase_deg`]);
        const i = mag.findIndex((m, k) => k + 1 < mag.length && m !== null && mag[k + 1] !== null && m >= 0 && mag[k + 1] < 0);
        assert.ok(i >= 0, `${id}: a gain crossover`);
        assert.ok(phase[i] > -360 && phase[i] <= 0, `${id}: phase ${phase[i]}° at ${rows[i].freq_hz} Hz`);
        // the strip's PM is the distance of that phase to −180°
        const pm = Number((await liveMetric(page, id, "pm")).slice(0, -1));
        assert.ok(Math.abs(phase[i] + 180 - pm) < 3, `${id}: PM ${pm}° vs phase ${phase[i]}°`);
        // the DF and every computed harmonic (3 … the harmonic selected), magnitude and phase
        for (const column of ["df_mag_db", "df_phase_deg", "hosidf3_mag_db", "hosidf3_phase_deg", "hosidf5_mag_db",
          "hosidf5_phase_deg"]) {
          assert.ok(`${id}_${column}` in rows[0], `${id}_${column} exported`);
        }
      }
      await page.locator("[data-chart=bode-phase]").screenshot({ path: path.join(SCREENSHOT_DIR, "bode-phase-custom-plant.png") });
      assert.deepEqual(problems, []);
    });
  });

  test("a legend name solos a controller (the others dimmed), again un-solos; its colour box still hides it", async () => {
    await withPage(async ({ page, problems }) => {
      await openApp(page);
      const card = page.locator("[data-chart=bode-magnitude]");
      const before = await chartPixels(page, "bode-magnitude");
      await card.locator(".u-legend .u-series").nth(8).locator(".u-label").click(); // CgLp-PI²D
      for (const chart of ["bode-magnitude", "bode-phase", "sensitivity"]) {
        const soloCard = page.locator(`[data-chart=${chart}]`);
        assert.equal(await soloCard.getAttribute("data-solo"), "cglp_pi2d", chart);
        assert.deepEqual((await soloCard.getAttribute("data-dimmed")).split(","),
          PRESET_IDS.filter((id) => id !== "cglp_pi2d"), `${chart}: the other seven dimmed`);
      }
      assert.equal(await card.locator(".u-legend .u-series.solo-dimmed").count(), 7);
      assert.ok(!(await chartPixels(page, "bode-magnitude")).equals(before), "redrawn dimmed");
      assert.equal((await card.getAttribute("data-series-shown")).split(",").length, 8, "dimmed, not hidden");
      await card.locator(".u-legend .u-series").nth(8).locator(".u-label").click();
      assert.equal(await card.getAttribute("data-solo"), null, "un-solo");
      assert.equal(await card.locator(".u-legend .u-series.solo-dimmed").count(), 0);
      // the colour box toggles visibility as before
      await card.locator(".u-legend .u-series").nth(1).locator(".u-marker").click();
      await page.waitForFunction(() =>
        !document.querySelector("[data-chart=bode-phase]").dataset.seriesShown.split(",").includes("pid"));
      assert.equal(await page.locator("[data-toggle=pid]").isChecked(), false);
      assert.deepEqual(problems, []);
    });
  });

  test("a pinned reference ghost stays while another parameter moves, and unpins", async () => {
    await withPage(async ({ page, problems }) => {
      await openApp(page);
      await page.locator("[data-action=pin-ghost]").click();
      const card = page.locator("[data-chart=bode-magnitude]");
      assert.deepEqual((await card.getAttribute("data-ghost")).split(","), PRESET_IDS);
      assert.match(await page.locator("[data-ghost-status]").innerText(), /8 curves pinned/);
      const revision = await drawnAnalysisRevision(page);
      const kp = page.locator("[data-param=k_p] input[type=number]");
      await page.locator("input[type=checkbox][data-param=normalize]").uncheck();
      await kp.fill("6");
      await kp.press("Enter");
      await waitForNewAnalysis(page, revision);
      await waitForDrawn(page, ["analyze"]);
      for (const chart of ["bode-magnitude", "bode-phase", "sensitivity"]) {
        assert.deepEqual((await page.locator(`[data-chart=${chart}]`).getAttribute("data-ghost")).split(","), PRESET_IDS,
          `${chart}: the ghost stays after k_p moved`);
      }
      // and while ω_r is dragged (the pointer still down)
      const { x, y } = await pressSliderThumb(page, "[data-param=w_r_rad_s] input[type=range]");
      await page.mouse.move(x + 30, y, { steps: 6 });
      await waitForCurrentAnalysis(page);
      assert.deepEqual((await card.getAttribute("data-ghost")).split(","), PRESET_IDS, "the ghost stays during a drag");
      const dragRevision = await drawnAnalysisRevision(page);
      await page.mouse.up();
      await waitForNewAnalysis(page, dragRevision);
      await waitForDrawn(page, ["analyze"]);
      const withGhost = await chartPixels(page, "bode-magnitude");
      await page.locator("[data-chart=bode-magnitude]").screenshot({ path: path.join(SCREENSHOT_DIR, "bode-ghost.png") });
      await page.locator("[data-action=unpin-ghost]").click();
      assert.equal(await card.getAttribute("data-ghost"), null);
      assert.ok(!(await chartPixels(page, "bode-magnitude")).equals(withGhost), "the ghost was drawn, and is gone");
      assert.deepEqual(problems, []);
    });
  });

  test("the plots open on about 1 Hz – 5 kHz; a box zoom holds through a drag and reset zoom restores the range", async () => {
    await withPage(async ({ page, problems }) => {
      await openApp(page);
      for (const chart of ["bode-magnitude", "bode-phase", "harmonic", "sensitivity"]) {
        const [min, max] = await xRange(page, chart);
        assert.ok(near(min, 1, 0.01) && near(max, 5000, 0.01), `${chart}: ${min} – ${max} Hz`);
      }
      assert.match(await page.locator("[data-zoom-hint]").innerText(), /Drag across a plot to zoom/);
      assert.ok(await page.locator("[data-action=reset-zoom]").isDisabled(), "nothing to reset yet");
      const over = await page.locator("[data-chart=bode-phase] .u-over").boundingBox();
      const y = over.y + over.height / 2;
      await page.mouse.move(over.x + over.width * 0.4, y);
      await page.mouse.down();
      await page.mouse.move(over.x + over.width * 0.7, y, { steps: 6 });
      await page.mouse.up();
      const zoomed = await xRange(page, "bode-phase");
      assert.ok(zoomed[0] > 10 && zoomed[1] < 2000 && zoomed[0] < zoomed[1], `zoomed to ${zoomed}`);
      assert.deepEqual(await xRange(page, "bode-magnitude"), zoomed, "the magnitude plot shows the same range");
      // a drag (new data on every step) keeps the user's range
      const revision = await drawnAnalysisRevision(page);
      const { x, y: sliderY } = await pressSliderThumb(page, "[data-param=w_r_rad_s] input[type=range]");
      await page.mouse.move(x + 25, sliderY, { steps: 6 });
      await waitForCurrentAnalysis(page);
      assert.deepEqual(await xRange(page, "bode-phase"), zoomed, "kept during the drag");
      await page.mouse.up();
      await waitForNewAnalysis(page, revision);
      await waitForDrawn(page, ["analyze"]);
      assert.deepEqual(await xRange(page, "bode-magnitude"), zoomed, "kept after the release");
      await page.locator("[data-action=reset-zoom]").click();
      for (const chart of ["bode-magnitude", "bode-phase"]) {
        const [min, max] = await xRange(page, chart);
        assert.ok(near(min, 1, 0.01) && near(max, 5000, 0.01), `${chart} after reset: ${min} – ${max} Hz`);
      }
      // a double-click resets too
      await page.mouse.move(over.x + over.width * 0.3, y);
      await page.mouse.down();
      await page.mouse.move(over.x + over.width * 0.6, y, { steps: 6 });
      await page.mouse.up();
      assert.ok((await xRange(page, "bode-phase"))[0] > 2);
      await page.mouse.dblclick(over.x + over.width * 0.5, y);
      const [min, max] = await xRange(page, "bode-phase");
      assert.ok(near(min, 1, 0.01) && near(max, 5000, 0.01), `after a double-click: ${min} – ${max} Hz`);
      assert.deepEqual(problems, []);
    });
  });

  test("the PNG is drawn at twice the device pixels with a clean title", async () => {
    await withPage(async ({ page, problems }) => {
      await openApp(page);
      const cssWidth = await page.locator("[data-chart=bode-magnitude] canvas").evaluate((c) => c.clientWidth);
      const download = page.waitForEvent("download");
      await page.locator("[data-export-png=bode-magnitude]").click();
      const png = await readFile(await (await download).path());
      assert.equal(png.subarray(1, 4).toString(), "PNG");
      const width = png.readUInt32BE(16);
      assert.equal(width, 2 * cssWidth, `PNG ${width} px wide for a ${cssWidth} px plot`);
      assert.doesNotMatch(await page.locator("[data-chart=bode-magnitude] h3").innerText(), /drag/);
      assert.deepEqual(problems, []);
    });
  });
});
