// Browser tests of the layout at three window sizes (1280×720, 1440×900, 1920×1080), after a closed-loop trust
// check: nothing overflows the page, no card or table overflows its card, no selector cuts its text
// (run with `npm run test:browser`, against RESETLAB_URL).

import { describe, test } from "node:test";
import assert from "node:assert/strict";
import { openApp, sharedBrowser } from "./helpers.mjs";
import { LAYOUT_SIZES, runTrustCheck } from "./screens.mjs";

const { withPage } = sharedBrowser();

/** The boxes that hold content: every element in one of them must lie inside it. */
const CARDS = ".chart-card, .table-host, .panel-section, .closed-loop, .tune-panel, .stage3d, .tune-side";

/**
 * In the page: what overflows. Each card scrolled into view first (content-visibility skips the layout of cards
 * off screen). A card overflows when it scrolls sideways (scrollWidth > clientWidth) or a visible descendant's box
 * lies outside the card's box; a select cuts its text when the chosen option is wider than its text area.
 */
function overflowsInPage(cardSelector) {
  const problems = [];
  const name = (node) => {
    const data = Object.entries(node.dataset ?? {}).map(([k, v]) => `[data-${k.replace(/[A-Z]/g, (c) => "-" + c.toLowerCase())}${v ? `="${v}"` : ""}]`);
    return `${node.tagName.toLowerCase()}${node.className && typeof node.className === "string" ? "." + node.className.trim().split(/\s+/).join(".") : ""}${data.slice(0, 2).join("")}`;
  };
  const root = document.documentElement;
  if (root.scrollWidth > root.clientWidth + 1) problems.push(`the page scrolls sideways: ${root.scrollWidth} > ${root.clientWidth}`);
  const shown = (node) => {
    const style = getComputedStyle(node);
    const box = node.getBoundingClientRect();
    return style.visibility !== "hidden" && style.display !== "none" && box.width > 1 && box.height > 1 &&
      !node.closest(".visually-hidden, [hidden]");
  };
  for (const card of document.querySelectorAll(cardSelector)) {
    if (!shown(card)) continue;
    card.scrollIntoView({ block: "start" });
    if (card.scrollWidth > card.clientWidth + 1) {
      problems.push(`${name(card)} scrolls sideways: ${card.scrollWidth} > ${card.clientWidth}`);
    }
    const outer = card.getBoundingClientRect();
    for (const child of card.querySelectorAll("*")) {
      if (!shown(child) || child.closest(".u-legend .u-series[style*='display: none']")) continue;
      const box = child.getBoundingClientRect();
      const out = box.left < outer.left - 1 || box.right > outer.right + 1 || box.top < outer.top - 1 ||
        box.bottom > outer.bottom + 1;
      if (out) {
        problems.push(`${name(child)} (${Math.round(box.left)}–${Math.round(box.right)} × ${Math.round(box.top)}–` +
          `${Math.round(box.bottom)}) outside ${name(card)} (${Math.round(outer.left)}–${Math.round(outer.right)} × ` +
          `${Math.round(outer.top)}–${Math.round(outer.bottom)})`);
        break; // one per card is enough to say where
      }
    }
  }
  const canvas = document.createElement("canvas").getContext("2d");
  for (const select of document.querySelectorAll("select")) {
    if (!shown(select)) continue;
    const style = getComputedStyle(select);
    canvas.font = `${style.fontWeight} ${style.fontSize} ${style.fontFamily}`;
    const text = select.selectedOptions[0]?.textContent ?? "";
    const arrowPx = 20; // the drop-down arrow's room
    const room = select.clientWidth - parseFloat(style.paddingLeft) - parseFloat(style.paddingRight) - arrowPx;
    const need = canvas.measureText(text).width;
    if (need > room + 1) problems.push(`select ${name(select)} cuts "${text}": needs ${Math.ceil(need)} px, has ${Math.floor(room)}`);
  }
  window.scrollTo(0, 0);
  return problems;
}

describe("layout at three window sizes", () => {
  for (const [width, height] of LAYOUT_SIZES) {
    test(`at ${width}×${height} after a trust check nothing overflows its card`, async () => {
      await withPage(async ({ page, problems }) => {
        await openApp(page);
        await runTrustCheck(page);
        const overflows = await page.evaluate(overflowsInPage, CARDS);
        assert.deepEqual(overflows, []);
        // the trust-check table is shown in full: every column inside the page's plot area
        const table = await page.locator("[data-table=closed-loop-check]").boundingBox();
        const plots = await page.locator("main.plots").boundingBox();
        assert.ok(table.x >= plots.x && table.x + table.width <= plots.x + plots.width,
          `check table ${JSON.stringify(table)} in ${JSON.stringify(plots)}`);
        assert.deepEqual(problems, []);
      }, { width, height });
    });
  }

  test("at 1280×720 a finished tuning run (plot, hover caption, reasons) stays inside its cards", async () => {
    await withPage(async ({ page, problems }) => {
      await openApp(page);
      await page.locator("[data-tune-input=maxiter]").fill("1");
      await page.locator("[data-tune-input=popsize]").fill("3");
      await page.locator("[data-tune-input=duration_s]").fill("2");
      await page.locator("[data-action=tune-start]").click();
      await page.waitForSelector("[data-panel=tune][data-done]", { timeout: 120_000 });
      const over = page.locator("[data-chart=tune-scatter] .u-over");
      await over.scrollIntoViewIfNeeded();
      const box = await over.boundingBox();
      await page.mouse.move(box.x + box.width * 0.4, box.y + box.height / 2);
      await page.waitForFunction(() => /rms .* µm, PM/.test(document.querySelector("[data-tune-hover]").textContent));
      assert.ok((await page.locator("[data-tune-reasons] li").count()) >= 2);
      assert.deepEqual(await page.evaluate(overflowsInPage, CARDS), []);
      // the caption sits inside the card with room below it
      const caption = await page.locator("[data-tune-hover]").boundingBox();
      const card = await page.locator("[data-chart=tune-scatter]").boundingBox();
      assert.ok(caption.y + caption.height <= card.y + card.height - 2, `caption ${JSON.stringify(caption)} card ${JSON.stringify(card)}`);
      assert.deepEqual(problems, []);
    }, { width: 1280, height: 720 });
  });

  test("no table overflows its card at 1440×900 after a trust check", async () => {
    await withPage(async ({ page }) => {
      await openApp(page);
      await runTrustCheck(page);
      const tables = await page.evaluate(() => [...document.querySelectorAll("table.data-table")].map((table) => {
        table.scrollIntoView({ block: "start" });
        const card = table.closest(".table-host, .chart-card, .panel-section, .tune-side");
        const a = table.getBoundingClientRect();
        const b = card.getBoundingClientRect();
        return { table: table.dataset.table ?? table.className, inside: a.left >= b.left - 1 && a.right <= b.right + 1,
          scrolls: card.scrollWidth > card.clientWidth + 1, shown: a.width > 0 };
      }));
      const shown = tables.filter((t) => t.shown);
      assert.ok(shown.some((t) => t.table === "closed-loop-check") && shown.some((t) => t.table === "margins"));
      assert.deepEqual(shown.filter((t) => !t.inside || t.scrolls), []);
    }, { width: 1440, height: 900 });
  });
});
