// Full-page screenshots of the app at three window sizes after a closed-loop trust check, for the layout notes:
//   RESETLAB_URL=http://127.0.0.1:8766/ node tests/browser/screens.mjs before   → docs/screenshots/before-<W>x<H>.png
// (not a test: node --test picks up only *.test.mjs).

import { execFileSync } from "node:child_process";
import path from "node:path";
import { fileURLToPath } from "node:url";
import { launchBrowser, newPage, openApp } from "./helpers.mjs";

export const LAYOUT_SIZES = [[1280, 720], [1440, 900], [1920, 1080]];

const here = path.dirname(fileURLToPath(import.meta.url));
const outDir = path.join(here, "../../docs/screenshots");

/** Run the closed-loop check against simulation at its default frequencies and wait for its table. */
export async function runTrustCheck(page) {
  const panel = page.locator("[data-plot=pseudo_sensitivity]");
  await panel.locator("[data-action=closed-loop-check]").click();
  await page.waitForFunction(() => document.querySelectorAll("[data-check-controller]").length > 0 &&
    !document.getElementById("busy")?.hasAttribute("data-busy"), null, { timeout: 120_000 });
}

/** Scroll through the page a window at a time so that the plots drawn only on screen are drawn, then back up. */
export async function visitWholePage(page) {
  const { scrollHeight, innerHeight } = await page.evaluate(() =>
    ({ scrollHeight: document.documentElement.scrollHeight, innerHeight: window.innerHeight }));
  for (let y = 0; y < scrollHeight; y += innerHeight) {
    await page.evaluate((top) => window.scrollTo(0, top), y);
    await page.waitForTimeout(300);
    await page.waitForFunction(() => !document.getElementById("busy")?.hasAttribute("data-busy"), null,
      { timeout: 120_000 });
  }
  await page.evaluate(() => window.scrollTo(0, 0));
}

/** Quantise a screenshot to 256 colours (Pillow from the project's venv) so that it stays small in the repo. */
function shrink(file) {
  const python = path.join(here, "../../.venv/bin/python");
  const script = "import sys; from PIL import Image; " +
    "Image.open(sys.argv[1]).convert('RGB').quantize(256).save(sys.argv[1], optimize=True)";
  execFileSync(python, ["-c", script, file]);
}

async function main() {
  const label = process.argv[2] ?? "after";
  const browser = await launchBrowser();
  try {
    for (const [width, height] of LAYOUT_SIZES) {
      const { page, context } = await newPage(browser, { width, height });
      await openApp(page);
      await runTrustCheck(page);
      await visitWholePage(page);
      // a full-page capture does not bring off-screen cards on screen: content-visibility would leave them blank
      await page.addStyleTag({ content: "* { content-visibility: visible !important; }" });
      await page.waitForTimeout(500);
      const file = path.join(outDir, `${label}-${width}x${height}.png`);
      await page.screenshot({ path: file, fullPage: true });
      shrink(file);
      console.log(file);
      await context.close();
    }
  } finally {
    await browser.close();
  }
}

if (process.argv[1] === fileURLToPath(import.meta.url)) await main();
