// Shared helpers for the browser tests and the latency bench: Chromium through playwright-core (installed in
// frontend/node_modules), the server URL from RESETLAB_URL.

import { createRequire } from "node:module";
import { after, before } from "node:test";
import { fileURLToPath } from "node:url";
import path from "node:path";

const here = path.dirname(fileURLToPath(import.meta.url));
const require = createRequire(path.join(here, "../../frontend/package.json"));
const { chromium } = require("playwright-core");

export const SCREENSHOT_DIR = path.join(here, "screenshots");

export function serverUrl() {
  const url = process.env.RESETLAB_URL;
  if (!url) {
    throw new Error("set RESETLAB_URL to a running ResetLab server, e.g. RESETLAB_URL=http://127.0.0.1:8766/");
  }
  return url.endsWith("/") ? url : url + "/";
}

/** The system Chromium (CHROMIUM_PATH overrides) and the switches the tests and the bench launch it with. */
export const CHROMIUM_PATH = process.env.CHROMIUM_PATH ?? "/usr/bin/chromium";
export const CHROMIUM_ARGS = ["--no-sandbox", "--disable-gpu", "--disable-background-networking",
  "--disable-component-update", "--disable-sync", "--no-first-run"];

export async function launchBrowser() {
  return chromium.launch({ executablePath: CHROMIUM_PATH, headless: true, args: CHROMIUM_ARGS });
}

/** A page that records console errors and uncaught exceptions. */
export async function newPage(browser, { width = 1500, height = 1000 } = {}) {
  const context = await browser.newContext({ viewport: { width, height }, acceptDownloads: true });
  const page = await context.newPage();
  const problems = [];
  page.on("console", (message) => {
    if (message.type() === "error") problems.push(`console.error: ${message.text()}`);
  });
  page.on("pageerror", (error) => problems.push(`page error: ${error.message}`));
  return { page, context, problems };
}

/** Open the app (optionally with a hash) and wait for the first frequency and time plots. */
export async function openApp(page, hash = "") {
  await page.goto(serverUrl() + hash);
  await waitForDrawn(page, APP_CHANNELS);
}

/** The channels the app has drawn since it opened (its body's data-drawn-… marks). */
export const APP_CHANNELS = ["analyze", "step", "sine", "noise"];
export const drawnKey = (channel) => `drawn${channel[0].toUpperCase()}${channel.slice(1)}`;

/** In the page: every key drawn at least once and no request in flight (the argument: drawnKey of each channel). */
export const drawnAndIdle = (keys) => keys.every((key) => document.body.dataset[key] !== undefined) &&
  !document.getElementById("busy")?.hasAttribute("data-busy");

/** Wait until every channel has drawn at least once and no request is in flight. */
export async function waitForDrawn(page, channels = ["analyze"], timeoutMs = 60_000) {
  await page.waitForFunction(drawnAndIdle, channels.map(drawnKey), { timeout: timeoutMs });
}

/** Wait for the analysis of a store revision newer than `afterRevision` to be drawn. */
export async function waitForNewAnalysis(page, afterRevision, timeoutMs = 30_000) {
  await page.waitForFunction(
    (after) => Number(document.body.dataset.drawnAnalyze ?? -1) > after &&
      !document.querySelector("[data-chart=bode-magnitude]")?.hasAttribute("data-busy"),
    afterRevision,
    { timeout: timeoutMs },
  );
}

/**
 * Wait until the frequency plots show the design's current revision, e.g. a drag's last step while the mouse is
 * still down (the busy marks stay on from a drag's first request to its release).
 */
export async function waitForCurrentAnalysis(page, timeoutMs = 30_000) {
  await page.waitForFunction(
    () => Number(document.body.dataset.drawnAnalyze ?? -1) >= Number(document.body.dataset.revision),
    null,
    { timeout: timeoutMs },
  );
}

export async function drawnAnalysisRevision(page) {
  return page.evaluate(() => Number(document.body.dataset.drawnAnalyze ?? -1));
}

export async function marginText(page, controller, metric) {
  return page.locator(`[data-controller=${controller}] [data-metric=${metric}]`).first().innerText();
}

/** PNG bytes of a chart's canvas, to tell whether it was redrawn. */
export async function chartPixels(page, key) {
  return page.locator(`[data-chart=${key}] canvas`).first().screenshot();
}

/** Drag a range input's thumb by `fraction` of its width with the mouse (real pointer events). */
export async function dragSlider(page, selector, fraction, steps = 12) {
  const { x, y, usable } = await pressSliderThumb(page, selector);
  await page.mouse.move(x + usable * fraction, y, { steps });
  await page.mouse.up();
}

/** Press the mouse on a range input's thumb; where it pressed and the track's usable width, for the moves after. */
export async function pressSliderThumb(page, selector) {
  const slider = page.locator(selector);
  const box = await slider.boundingBox();
  const { value, max } = await slider.evaluate((input) => ({ value: Number(input.value), max: Number(input.max) }));
  const thumbHalfPx = 8;
  const usable = box.width - 2 * thumbHalfPx;
  const x = box.x + thumbHalfPx + (usable * value) / max;
  const y = box.y + box.height / 2;
  await page.mouse.move(x, y);
  await page.mouse.down();
  return { x, y, usable };
}

/** The eight preset ids, in the API's order. */
export const PRESET_IDS = ["pid", "pi2d", "picid", "c_iblpf", "c_ibhpf", "c_lpf", "c_hpf", "cglp_pi2d"];

/**
 * One Chromium for the test file (launched before its tests, closed after) and `withPage(fn, options)`,
 * which runs `fn` on a fresh page and always closes its context.
 */
export function sharedBrowser() {
  let browser;
  before(async () => {
    serverUrl(); // fail early and clearly without RESETLAB_URL
    browser = await launchBrowser();
  });
  after(async () => {
    await browser?.close();
  });
  return {
    get browser() {
      return browser;
    },
    async withPage(fn, options) {
      const session = await newPage(browser, options);
      try {
        await fn(session);
      } finally {
        await session.context.close();
      }
    },
  };
}
