// Browser tests of the Design map panel against a live server: RESETLAB_URL=http://127.0.0.1:8766/ (run with
// `npm run test:browser` in frontend/). The map is drawn from a server sweep, the hover reads a cell, a click
// applies that design (the parameters, the margins table and the marker follow), and a cancel stops the sweep.

import { describe, test } from "node:test";
import assert from "node:assert/strict";
import path from "node:path";
import { openApp, SCREENSHOT_DIR, sharedBrowser, waitForCurrentAnalysis } from "./helpers.mjs";

const { withPage } = sharedBrowser();

async function setAxis(page, k, { name, min, max, points, scale }) {
  const field = (f) => page.locator(`[data-map-axis="${k}"][data-map-field=${f}]`);
  if (name) await field("name").selectOption(name);
  for (const [f, v] of [["min", min], ["max", max], ["points", points]]) {
    if (v !== undefined) await field(f).fill(String(v));
    if (v !== undefined) await field(f).dispatchEvent("change");
  }
  if (scale) await field("scale").selectOption(scale);
}

/** The CSS pixel (in the page) of cell (row, col) of the drawn map. */
async function cellPoint(page, row, col) {
  const canvas = page.locator("[data-map-canvas]");
  const box = await canvas.boundingBox();
  const d = await canvas.evaluate((c) => ({ ...c.dataset }));
  const rows = Number(d.rows), cols = Number(d.cols);
  const left = Number(d.plotLeft), top = Number(d.plotTop), width = Number(d.plotWidth), height = Number(d.plotHeight);
  return {
    x: box.x + left + ((col + 0.5) / cols) * width,
    y: box.y + top + height - ((row + 0.5) / rows) * height,
  };
}

/** Hover cell (row, col) until the readout names it (the page may still move under the pointer), return the point. */
async function hoverCell(page, row, col) {
  for (let attempt = 0; attempt < 20; attempt++) {
    await page.locator("[data-map-canvas]").scrollIntoViewIfNeeded();
    const at = await cellPoint(page, row, col);
    await page.mouse.move(at.x, at.y);
    const hover = await page.locator("[data-map-hover]").evaluate((h) => [h.dataset.row, h.dataset.col]);
    if (hover[0] === String(row) && hover[1] === String(col)) return at;
    await page.waitForTimeout(100);
  }
  assert.fail(`the hover readout never named cell (${row}, ${col})`);
}

describe("design map", () => {
  test("draws a γ × ω_r map with the PM floor's contour; hover reads a cell and a click applies it", async () => {
    await withPage(async ({ page, problems }) => {
      await openApp(page);
      const panel = page.locator("[data-panel=design-map]");
      await panel.scrollIntoViewIfNeeded();
      await setAxis(page, 0, { name: "gamma", min: -0.5, max: 0.5, points: 5, scale: "linear" });
      await setAxis(page, 1, { name: "w_r_rad_s", points: 4 });
      const posted = page.waitForRequest((r) => r.url().endsWith("/api/sweep") && r.method() === "POST");
      await page.locator("[data-action=map-start]").click();
      const body = (await posted).postDataJSON();
      assert.deepEqual(Object.keys(body.grid), ["gamma", "w_r_rad_s"]);
      assert.deepEqual(body.grid.gamma, { min: -0.5, max: 0.5, points: 5, scale: "linear" });
      assert.equal(body.grid.w_r_rad_s.scale, "log");
      assert.deepEqual(body.metrics, ["pm_deg"]);
      await page.waitForSelector("[data-panel=design-map][data-done=done]", { timeout: 60_000 });
      const canvas = page.locator("[data-map-canvas]");
      const data = await canvas.evaluate((c) => ({ ...c.dataset }));
      assert.equal(data.drawn, "true");
      assert.equal(data.cells, "20");
      assert.equal(data.rows, "5");
      assert.equal(data.cols, "4");
      assert.ok(Number(data.contourSegments) > 0, "the 25° floor crosses this map");
      assert.match(await page.locator("[data-map-status]").innerText(), /^20 of 20 cells in [\d.]+ s on local pool/);
      // the cells are painted: distinct colours at the centres of a high-PM and a low-PM cell
      const colours = await canvas.evaluate((c) => {
        const g = c.getContext("2d");
        const d = c.dataset;
        const px = (row, col) => {
          const x = Number(d.plotLeft) + ((col + 0.5) / Number(d.cols)) * Number(d.plotWidth);
          const y = Number(d.plotTop) + Number(d.plotHeight) - ((row + 0.5) / Number(d.rows)) * Number(d.plotHeight);
          return [...g.getImageData(Math.round(x), Math.round(y), 1, 1).data].slice(0, 3).join(",");
        };
        return [px(0, 0), px(4, 3)];
      });
      assert.notEqual(colours[0], colours[1]);
      assert.ok(!colours.includes("190,190,190"), "no cell is undefined");

      // hover: row 3 is γ = 0.25, column 1 the second ω_r
      const at = await hoverCell(page, 3, 1);
      const text = await page.locator("[data-map-hover]").innerText();
      assert.match(text, /γ = 0\.25/);
      const pm = Number(text.match(/phase margin (-?[\d.]+) °/)[1]);
      assert.ok(pm > 0 && pm < 90, text);

      // click: the design takes the cell's γ and ω_r, the margins table its PM, the marker sits on the cell
      await page.mouse.click(at.x, at.y);
      await waitForCurrentAnalysis(page);
      assert.equal(Number(await page.locator("[data-param=gamma] input[type=number]").inputValue()), 0.25);
      const applied = await panel.getAttribute("data-applied");
      const wR = Number(applied.match(/w_r_rad_s=([\d.e+]+)/)[1]);
      const shownHz = Number(await page.locator("[data-param=w_r_rad_s] input[type=number]").inputValue());
      assert.ok(Math.abs(shownHz - wR / (2 * Math.PI)) / shownHz < 1e-4, `${shownHz} Hz vs ${wR} rad/s`);
      // the margins table (the full analysis after the change) shows the cell's PM
      const pmCell = "[data-table=margins] [data-controller=cglp_pi2d] [data-metric=pm]";
      await page.waitForFunction(([sel, want]) => {
        const v = Number.parseFloat(document.querySelector(sel)?.textContent ?? "");
        return Number.isFinite(v) && Math.abs(v - want) < 0.06;
      }, [pmCell, pm], { timeout: 30_000 }).catch(async () => {
        assert.fail(`margins table ${await page.locator(pmCell).innerText()} vs map ${pm}°`);
      });
      await page.waitForFunction(() => document.querySelector("[data-map-canvas]")?.dataset.marker === "1.000,3.000",
        null, { timeout: 10_000 }).catch(async () => {
        assert.fail(`marker at ${await page.locator("[data-map-canvas]").getAttribute("data-marker")}, not on cell (3, 1)`);
      });
      await panel.screenshot({ path: path.join(SCREENSHOT_DIR, "designmap.png") });
      assert.deepEqual(problems, []);
    });
  });

  test("cancel stops the sweep and draws the cells computed", async () => {
    await withPage(async ({ page, problems }) => {
      await openApp(page);
      await page.locator("[data-panel=design-map]").scrollIntoViewIfNeeded();
      await setAxis(page, 0, { name: "gamma", min: -0.5, max: 0.5, points: 100 });
      await setAxis(page, 1, { name: "w_r_rad_s", points: 100 });
      await page.locator("[data-action=map-start]").click();
      await page.waitForFunction(() => /running: [1-9][\d,]* of 10,000/.test(
        document.querySelector("[data-map-status]")?.textContent ?? ""), null, { timeout: 60_000 });
      await page.locator("[data-action=map-start]").click(); // reads "cancel" while running
      await page.waitForSelector("[data-panel=design-map][data-done=cancelled]", { timeout: 10_000 });
      const text = await page.locator("[data-map-status]").innerText();
      const done = Number(text.match(/cancelled: ([\d,]+) of 10,000 cells/)[1].replace(/,/g, ""));
      assert.ok(done > 0 && done < 10_000, text);
      assert.equal(await page.locator("[data-action=map-start]").innerText(), "draw map");
      assert.equal(await page.locator("[data-map-canvas]").getAttribute("data-cells"), "10000");
      assert.deepEqual(problems, []);
    });
  });
});
