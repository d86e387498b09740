// Browser tests of the controls: undo/redo through history, errors in the UI's words on their fields, sliders
// that tune (a short drag moves far less than a decade), Bode handles pinned at the plot edge, and the time
// plots' measurement chain (encoder quantisation) in the simulate request and the caption.
// RESETLAB_URL=http://127.0.0.1:8773/ node --test tests/browser/controls.test.mjs

import { describe, test } from "node:test";
import assert from "node:assert/strict";
import path from "node:path";
import { openApp, pressSliderThumb, SCREENSHOT_DIR, sharedBrowser, waitForDrawn } from "./helpers.mjs";

const { withPage } = sharedBrowser();
const SLIDER = "[data-param=w_r_rad_s] input[type=range]";
const ENTRY = "[data-param=w_r_rad_s] input[type=number]";

/** ω_r in rad/s as the URL hash holds it. */
const hashWr = (page) => page.evaluate(() => Number(new URLSearchParams(location.hash.slice(1)).get("w_r_rad_s")));
const waitForHashWr = (page, expected) => page.waitForFunction(
  (value) => Math.abs(Number(new URLSearchParams(location.hash.slice(1)).get("w_r_rad_s")) / value - 1) < 1e-9,
  expected, { timeout: 20_000 });

describe("controls", () => {
  test("Back restores the ω_r before a committed slider change, Forward re-applies it, Ctrl+Z undoes", async () => {
    await withPage(async ({ page, problems }) => {
      await openApp(page);
      const before = await hashWr(page);
      assert.equal(before, 1317);
      const historyBefore = await page.evaluate(() => history.length);
      const { x, y } = await pressSliderThumb(page, SLIDER);
      await page.mouse.move(x + 30, y, { steps: 10 });
      await page.mouse.up();
      await page.waitForFunction((value) => new URLSearchParams(location.hash.slice(1)).get("w_r_rad_s") !== value,
        String(before));
      const after = await hashWr(page);
      assert.ok(after > before, `the drag right raised ω_r: ${after}`);
      // one entry for the whole drag (its release), not one per live step
      assert.equal(await page.evaluate(() => history.length), historyBefore + 1);
      await waitForDrawn(page, ["analyze", "step", "sine"]);

      await page.goBack();
      await waitForHashWr(page, before);
      // the entry shows it again (1317 rad/s = 209.607 Hz)
      await page.waitForFunction((entry) => Math.abs(Number(document.querySelector(entry).value) - 209.607) < 1e-3,
        ENTRY);
      await page.goForward();
      await waitForHashWr(page, after);
      assert.equal(await page.locator(SLIDER).evaluate((s) => s.closest(".param").hasAttribute("data-invalid")), false);

      // Ctrl+Z outside a text field moves back through the designs; Ctrl+Shift+Z forward again
      await page.locator("h2").first().click();
      await page.keyboard.press("Control+z");
      await waitForHashWr(page, before);
      await page.keyboard.press("Control+Shift+z");
      await waitForHashWr(page, after);
      // typed values are committed changes too
      await page.locator(ENTRY).fill("300");
      await page.locator(ENTRY).press("Enter");
      await waitForHashWr(page, 300 * 2 * Math.PI);
      await page.locator("h2").first().click();
      await page.keyboard.press("Control+z");
      await waitForHashWr(page, after);
      assert.deepEqual(problems, []);
    });
  });

  test("an out-of-range ω_r typed in Hz mode names the label and Hz on that field, which is marked", async () => {
    await withPage(async ({ page, problems }) => {
      await openApp(page);
      const revision = await page.evaluate(() => document.body.dataset.revision);
      await page.locator(ENTRY).fill("200000"); // 200 kHz > 1e6 rad/s = 159.2 kHz
      await page.locator(ENTRY).press("Enter");
      const error = page.locator("[data-param=w_r_rad_s] [data-error-for=w_r_rad_s]");
      await error.waitFor({ state: "visible" });
      assert.equal(await error.innerText(), "ω_r must be ≤ 159.2 kHz");
      assert.equal(await page.locator(ENTRY).getAttribute("aria-invalid"), "true");
      assert.ok(await page.locator(ENTRY).evaluate((input) => input.classList.contains("field-invalid")));
      assert.equal(await page.locator(ENTRY).getAttribute("aria-describedby"), await error.getAttribute("id"));
      // refused before it was sent: the design did not change
      assert.equal(await page.evaluate(() => document.body.dataset.revision), revision);
      assert.equal(await hashWr(page), 1317);
      // in rad/s the same refusal names rad/s
      await page.locator("label[for=units-rad_s]").click();
      await page.waitForFunction((selector) => document.querySelector(selector).textContent.endsWith("rad/s"),
        "[data-param=w_r_rad_s] [data-error-for=w_r_rad_s]");
      assert.equal(await error.innerText(), "ω_r must be ≤ 1e+6 rad/s");

      // a scenario field: its own message, under it, with its label and unit
      const sine = page.locator("input[data-scenario=sineFreqHz]");
      await sine.fill("600000");
      await sine.press("Enter");
      await sine.blur();
      const sineError = page.locator("[data-error-for=sineFreqHz]");
      await sineError.waitFor({ state: "visible" });
      assert.equal(await sineError.innerText(), "sine frequency must be ≤ 500 kHz");
      assert.equal(await sine.getAttribute("aria-invalid"), "true");
      assert.equal(await page.locator("[data-error-for=scenario]").isVisible(), false);
      await page.locator("section", { has: sine }).screenshot({ path: path.join(SCREENSHOT_DIR, "scenario-field-error.png") });
      // the design helper's target lead: the API's ±90° in degrees, on its field
      const lead = page.locator("[data-design=target_lead_deg]");
      await lead.fill("95");
      await page.locator("[data-action=design-solve]").click();
      const leadError = page.locator("[data-error-for=design]");
      await leadError.waitFor({ state: "visible" });
      assert.equal(await leadError.innerText(), "target lead at ω_c must be ≤ 90°");
      assert.equal(await lead.getAttribute("aria-invalid"), "true");
      assert.ok(await lead.evaluate((input) => input.classList.contains("field-invalid")));
      // corrected: the marks go
      await sine.fill("20");
      await sine.press("Enter");
      await sineError.waitFor({ state: "hidden" });
      assert.equal(await sine.getAttribute("aria-invalid"), "false");
      await page.waitForFunction(() => location.hash.includes("sine_hz=20&"));

      // refused again, then Ctrl+Z (outside the field): the design of the entry before comes back, and the field
      // shows its value instead of the refused text
      await sine.fill("-1");
      await sine.press("Enter");
      await sineError.waitFor({ state: "visible" });
      assert.equal(await sineError.innerText(), "sine frequency must be > 0 Hz");
      await page.locator("h2").first().click();
      await page.keyboard.press("Control+z");
      await page.waitForFunction(() => location.hash.includes("sine_hz=10&"));
      await sineError.waitFor({ state: "hidden" });
      assert.equal(await sine.inputValue(), "10");
      assert.deepEqual(problems, []);
    });
  });

  test("a 45 px drag of the ω_r slider moves it by far less than a decade", async () => {
    await withPage(async ({ page, problems }) => {
      await openApp(page);
      const before = await hashWr(page);
      const { x, y } = await pressSliderThumb(page, SLIDER);
      await page.mouse.move(x + 45, y, { steps: 15 });
      await page.mouse.up();
      await page.waitForFunction((value) => new URLSearchParams(location.hash.slice(1)).get("w_r_rad_s") !== value,
        String(before));
      const ratio = (await hashWr(page)) / before;
      assert.ok(ratio > 1.5 && ratio < 5, `45 px moved ω_r by ×${ratio.toFixed(2)} (two decades span the slider)`);
      // released: the slider spans two decades around the new value again, its thumb in the middle
      const { value, max } = await page.locator(SLIDER).evaluate((s) => ({ value: Number(s.value), max: Number(s.max) }));
      assert.equal(max, 200);
      assert.ok(Math.abs(value - 100) <= 1, `thumb at ${value} of ${max}`);
      // its title says what it spans: a tenth to ten times the value, in Hz
      const spanHz = (await hashWr(page)) / (2 * Math.PI);
      const [low, high] = (await page.locator(SLIDER).getAttribute("title")).split(" (")[0].split(" … ");
      const hz = (text) => Number(text.split(" ")[0]) * (text.endsWith("kHz") ? 1e3 : 1);
      assert.ok(Math.abs(hz(low) / (spanHz / 10) - 1) < 1e-3 && Math.abs(hz(high) / (spanHz * 10) - 1) < 1e-3,
        `slider spans ${low} … ${high} around ${spanHz} Hz`);

      // Shift+arrow: a fine step (1/1000 decade); arrow: 1/100 decade
      const start = await hashWr(page);
      await page.locator(SLIDER).focus();
      await page.keyboard.press("Shift+ArrowRight");
      await page.waitForFunction((value) => Number(new URLSearchParams(location.hash.slice(1)).get("w_r_rad_s")) !== value,
        start);
      const fine = (await hashWr(page)) / start;
      assert.ok(Math.abs(Math.log10(fine) - 0.001) < 2e-4, `Shift+→ moved ×${fine}`);

      // the wheel: a notch up two steps (1/50 decade), with Shift a fifth of a step; one committed change a burst
      const box = await page.locator(SLIDER).boundingBox();
      await page.mouse.move(box.x + box.width / 2, box.y + box.height / 2);
      const beforeWheel = await hashWr(page);
      await page.mouse.wheel(0, -100);
      await page.waitForFunction((value) => Number(new URLSearchParams(location.hash.slice(1)).get("w_r_rad_s")) !== value,
        beforeWheel);
      const notch = (await hashWr(page)) / beforeWheel;
      assert.ok(Math.abs(Math.log10(notch) - 0.02) < 2e-4, `a wheel notch moved ×${notch}`);
      const beforeFine = await hashWr(page);
      await page.keyboard.down("Shift");
      await page.mouse.wheel(0, -100);
      await page.keyboard.up("Shift");
      await page.waitForFunction((value) => Number(new URLSearchParams(location.hash.slice(1)).get("w_r_rad_s")) !== value,
        beforeFine);
      const fineNotch = (await hashWr(page)) / beforeFine;
      assert.ok(Math.abs(Math.log10(fineNotch) - 0.002) < 2e-4, `a Shift-wheel notch moved ×${fineNotch}`);
      assert.deepEqual(problems, []);
    });
  });

  test("a Bode handle dragged past the plot edge stays visible at the edge, grabbable, its value pinned", async () => {
    await withPage(async ({ page, problems }) => {
      await openApp(page);
      const knob = page.locator("[data-handle=w_r_rad_s]");
      const over = await page.locator("[data-chart=bode-magnitude] .u-over").boundingBox();
      const dragTo = async (targetX) => {
        const box = await knob.boundingBox();
        await page.mouse.move(box.x + box.width / 2, box.y + box.height / 2);
        await page.mouse.down();
        await page.mouse.move(targetX, box.y + box.height / 2, { steps: 12 });
        await page.mouse.up();
      };
      await dragTo(over.x + over.width + 250);
      await page.waitForFunction(() => document.querySelector("[data-handle=w_r_rad_s]").hasAttribute("data-at-edge") ||
        Number(new URLSearchParams(location.hash.slice(1)).get("w_r_rad_s")) > 1317);
      assert.ok(await knob.isVisible(), "the handle is still shown");
      const box = await knob.boundingBox();
      const centre = box.x + box.width / 2;
      assert.ok(Math.abs(centre - (over.x + over.width)) <= 2, `handle centre ${centre} at the right edge ${over.x + over.width}`);
      const pinned = await hashWr(page);
      assert.ok(pinned > 1317 * 10, `ω_r went to the edge's frequency: ${pinned} rad/s`);
      // further past the edge: the value stays at the edge's frequency
      await dragTo(over.x + over.width + 400);
      await page.waitForTimeout(300);
      assert.ok(Math.abs((await hashWr(page)) / pinned - 1) < 0.01, "pinned at the edge");
      // and it can be dragged back in
      await dragTo(over.x + over.width * 0.6);
      await page.waitForFunction((value) => Number(new URLSearchParams(location.hash.slice(1)).get("w_r_rad_s")) < value,
        pinned / 2);
      assert.equal(await knob.getAttribute("data-at-edge"), null);
      assert.deepEqual(problems, []);
    });
  });

  test("encoder quantisation (on by default, the paper's setup) switched off changes the simulate request and the time plots' caption", async () => {
    await withPage(async ({ page, problems }) => {
      const bodies = [];
      page.on("request", (request) => {
        if (request.url().endsWith("/api/simulate")) bodies.push(JSON.parse(request.postData()));
      });
      page.on("websocket", (socket) => socket.on("framesent", ({ payload }) => {
        const message = JSON.parse(String(payload));
        if (message.path === "simulate") bodies.push(message.body);
      }));
      await openApp(page);
      const caption = page.locator("[data-time-caption=sine]");
      assert.match(await caption.innerText(), /^encoder 100 nm, noise off; y-range: steady state/);
      assert.ok(bodies.length > 0 && bodies.every((body) => body.quantization_um === 0.1 && body.noise_rms_um === 0));
      const range = (await page.locator("[data-chart=sine-error]").getAttribute("data-y-range")).split(",").map(Number);
      assert.ok(range.length === 2 && range[0] < 0 && range[1] > 0, `steady-state range ${range}`);

      await page.locator("[data-chart=sine-error]").screenshot({ path: path.join(SCREENSHOT_DIR, "sine-quantised.png") });
      const sent = bodies.length;
      await page.locator("input[data-scenario=quantization]").uncheck();
      await page.waitForFunction(() => document.querySelector("[data-time-caption=sine]").textContent
        .startsWith("encoder quantisation off, noise off"));
      await waitForDrawn(page, ["step", "sine", "noise"]);
      const after = bodies.slice(sent);
      assert.ok(after.length >= 3, `${after.length} simulations after the switch`);
      assert.ok(after.every((body) => body.quantization_um === 0), JSON.stringify(after.map((b) => b.quantization_um)));
      assert.match(await page.locator("[data-time-caption=step]").innerText(), /^encoder quantisation off, noise off$/);
      assert.match(await page.evaluate(() => location.hash), /quant=0&quant_um=0.1/);
      assert.deepEqual(problems, []);
    });
  });
});
