// Browser tests of the reset trigger (shaped reset): the panel, its Bode handle, the request bodies, the hash and the
// design helper's Propose / Apply, against a live server: RESETLAB_URL=http://127.0.0.1:8766/.

import { describe, test } from "node:test";
import assert from "node:assert/strict";
import {
  chartPixels, drawnAnalysisRevision, openApp, serverUrl, sharedBrowser, waitForCurrentAnalysis, waitForDrawn,
  waitForNewAnalysis,
} from "./helpers.mjs";

const { withPage } = sharedBrowser();
const W_50_HZ = 2 * Math.PI * 50;

/** Every analyze and simulate body the page sends, over the socket or HTTP. */
function captureBodies(page) {
  const bodies = { analyze: [], simulate: [], check: [] };
  page.on("websocket", (socket) => socket.on("framesent", ({ payload }) => {
    const message = JSON.parse(payload);
    if (message.path in bodies) bodies[message.path].push(message.body);
  }));
  page.on("request", (request) => {
    const url = request.url();
    if (url.endsWith("/api/analyze")) bodies.analyze.push(request.postDataJSON());
    if (url.endsWith("/api/simulate")) bodies.simulate.push(request.postDataJSON());
    if (url.endsWith("/api/closed_loop_check")) bodies.check.push(request.postDataJSON());
  });
  return bodies;
}

const hashOf = async (page) => new URLSearchParams(await page.evaluate(() => location.hash.slice(1)));

async function setNumber(page, selector, value) {
  const input = page.locator(selector);
  await input.fill(String(value));
  await input.press("Enter");
}

describe("reset trigger", () => {
  test("a lead trigger: the bodies carry reset_trigger, the DF phase plot changes, the hash round-trips", async () => {
    await withPage(async ({ page, problems }) => {
      const bodies = captureBodies(page);
      await openApp(page);
      // the handle is off while there is no trigger
      assert.equal(await page.locator("[data-handle=trigger_corner]").isHidden(), true);
      const phaseBefore = await chartPixels(page, "bode-phase");
      let revision = await drawnAnalysisRevision(page);
      await page.selectOption("select[data-trigger=kind]", "lead");
      await waitForNewAnalysis(page, revision);
      revision = await drawnAnalysisRevision(page);
      await setNumber(page, "input[type=number][data-trigger=corner_hz]", 50);
      await waitForNewAnalysis(page, revision);
      await waitForDrawn(page);
      const last = bodies.analyze.at(-1);
      const byId = Object.fromEntries(last.controllers.map((c) => [c.preset, c]));
      assert.deepEqual(byId.picid.reset_trigger.num, [10, 10 * W_50_HZ]);
      assert.deepEqual(byId.picid.reset_trigger.den, [1, 10 * W_50_HZ]);
      assert.ok(byId.cglp_pi2d.reset_trigger, "every reset controller gets it");
      assert.equal(byId.pid.reset_trigger, undefined, "a linear controller has nothing to trigger");
      assert.equal(byId.pi2d.reset_trigger, undefined);
      assert.ok(!(await chartPixels(page, "bode-phase")).equals(phaseBefore), "the DF phase plot changed");
      assert.equal(await page.locator("[data-handle=trigger_corner]").isVisible(), true);
      assert.match(await page.locator("[data-trigger-summary]").innerText(), /lead C_s, corner 50 Hz/);

      // opt picid out, and a minimum reset interval of 2 ms (simulations and checks carry it)
      revision = await drawnAnalysisRevision(page);
      await page.locator("input[data-trigger-apply=picid]").uncheck();
      await waitForNewAnalysis(page, revision);
      const optedOut = Object.fromEntries(bodies.analyze.at(-1).controllers.map((c) => [c.preset, c]));
      assert.equal(optedOut.picid.reset_trigger, undefined);
      assert.ok(optedOut.c_lpf.reset_trigger);
      const simulations = bodies.simulate.length;
      await setNumber(page, "input[data-trigger=min_reset_interval_ms]", 2);
      await page.waitForFunction(() => new URLSearchParams(location.hash.slice(1)).get("trig_gap_s") === "0.002");
      await waitForDrawn(page, ["analyze", "step", "sine", "noise"]);
      const withGap = bodies.simulate.slice(simulations);
      assert.ok(withGap.length > 0, "the time plots were simulated again");
      assert.ok(withGap.every((body) => body.min_reset_interval_s === 0.002), JSON.stringify(withGap.map((b) => b.min_reset_interval_s)));

      const hash = await hashOf(page);
      assert.equal(hash.get("trig"), "lead");
      assert.equal(hash.get("trig_hz"), "50");
      assert.equal(hash.get("trig_off"), "picid");
      // the hash round-trips: a fresh page opened on it shows the same trigger and sends the same bodies
      const link = await page.evaluate(() => location.hash);
      const fresh = captureBodies(page);
      await page.goto(serverUrl() + "?reload" + link);
      await waitForDrawn(page);
      assert.equal(await page.locator("select[data-trigger=kind]").inputValue(), "lead");
      assert.equal(await page.locator("input[type=number][data-trigger=corner_hz]").inputValue(), "50");
      assert.equal(await page.locator("input[data-trigger=min_reset_interval_ms]").inputValue(), "2");
      assert.equal(await page.locator("input[data-trigger-apply=picid]").isChecked(), false);
      assert.equal(await page.evaluate(() => location.hash), link);
      const reopened = Object.fromEntries(fresh.analyze.at(-1).controllers.map((c) => [c.preset, c]));
      assert.deepEqual(reopened.c_lpf.reset_trigger, byId.c_lpf.reset_trigger);
      assert.equal(reopened.picid.reset_trigger, undefined);
      assert.deepEqual(problems, []);
    });
  });

  test("the corner's Bode handle moves the corner (keys and drag)", async () => {
    await withPage(async ({ page, problems }) => {
      await openApp(page, "#trig=lag&trig_hz=20");
      const handle = page.locator("[data-handle=trigger_corner]");
      assert.equal(await handle.isVisible(), true);
      let revision = await drawnAnalysisRevision(page);
      await handle.focus();
      await handle.press("PageUp"); // a tenth of a decade
      await waitForNewAnalysis(page, revision);
      const corner = Number(new URLSearchParams(await page.evaluate(() => location.hash.slice(1))).get("trig_hz"));
      assert.ok(Math.abs(corner / (20 * 10 ** 0.1) - 1) < 1e-4, `corner ${corner}`);
      // a drag to the left lowers the corner, live, and the release commits it to the hash
      revision = await drawnAnalysisRevision(page);
      const box = await handle.boundingBox();
      await page.mouse.move(box.x + box.width / 2, box.y + box.height / 2);
      await page.mouse.down();
      await page.mouse.move(box.x - 60, box.y + box.height / 2, { steps: 6 });
      await waitForCurrentAnalysis(page);
      await page.mouse.up();
      await waitForNewAnalysis(page, revision);
      const dragged = Number(new URLSearchParams(await page.evaluate(() => location.hash.slice(1))).get("trig_hz"));
      assert.ok(dragged < corner * 0.9, `dragged to ${dragged} from ${corner}`);
      assert.equal(await page.locator("input[type=number][data-trigger=corner_hz]").inputValue(),
        String(Number(dragged.toPrecision(6))));
      assert.deepEqual(problems, []);
    });
  });

  test("Propose shows resets per period and peaks before and after; Apply puts the proposal in the design", async () => {
    await withPage(async ({ page, problems }) => {
      await openApp(page);
      await page.selectOption("select[data-trigger=controller]", "picid");
      await page.locator("[data-action=trigger-propose]").click();
      await page.locator("[data-trigger-result=kind]").filter({ hasText: /lead|lag/ }).waitFor({ timeout: 60_000 });
      const rows = page.locator("[data-table=trigger-proposal] tbody tr");
      assert.equal(await rows.count(), 6);
      const cell = async (freq, metric) =>
        Number(await page.locator(`[data-table=trigger-proposal] tr[data-freq-hz="${freq}"] [data-metric=${metric}]`).innerText());
      // picid at 5 Hz resets far more than twice per period without the trigger, twice with it
      assert.ok((await cell(5, "predicted_resets_before")) > 2);
      assert.ok((await cell(5, "simulated_resets_before")) > 2);
      assert.equal(await cell(5, "predicted_resets_after"), 2);
      assert.equal(await cell(5, "simulated_resets_after"), 2);
      assert.ok((await cell(5, "simulated_peak_db_after")) < (await cell(5, "simulated_peak_db_before")));
      assert.equal(await page.locator("[data-trigger-result=restores]").innerText(), "yes");
      assert.match(await page.locator("[data-trigger-note]").innerText(), /twice per period/);
      const kind = await page.locator("[data-trigger-result=kind]").innerText();
      const cornerText = await page.locator("[data-trigger-result=corner_hz]").innerText();
      const revision = await drawnAnalysisRevision(page);
      const apply = page.locator("[data-action=trigger-apply]");
      assert.equal(await apply.isEnabled(), true);
      await apply.click();
      await waitForNewAnalysis(page, revision);
      assert.equal(await page.locator("select[data-trigger=kind]").inputValue(), kind);
      const corner = Number(new URLSearchParams(await page.evaluate(() => location.hash.slice(1))).get("trig_hz"));
      assert.ok(Math.abs(corner / Number(cornerText) - 1) < 1e-3, `${corner} vs ${cornerText}`);
      assert.equal(await apply.isEnabled(), false);
      assert.equal(await page.locator("[data-trigger-status]").innerText(), "applied");
      // a band the server refuses is shown next to the band
      await page.locator("[data-trigger-band=lo]").fill("0.01");
      await page.locator("[data-action=trigger-propose]").click();
      await page.locator("[data-error-for=trigger]").filter({ hasText: /band_hz|0\.1 Hz/ }).waitFor();
      assert.equal(await page.locator("[data-trigger-band=lo]").getAttribute("aria-invalid"), "true");
      assert.deepEqual(problems.filter((p) => !/status of 422/.test(p)), []);
    });
  });
});
