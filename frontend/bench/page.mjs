// The page as the latency bench drives it: { goto, evaluate, mouse, problems, close }.
//
// cdpPage (the default) launches the system Chromium itself and drives it over the DevTools protocol with
// chrome-remote-interface, using only what the bench needs: Runtime (evaluate, console errors), Page (navigate,
// init script), Emulation (viewport, focus) and Input (the mouse). No Network domain and no automation framework
// sit in the page's way, so the page runs as in a user's browser, with one client asking for little.
// playwrightPage (--playwright) drives the same page through Playwright, as the browser tests do. Playwright
// enables Network, Runtime, Page and Log on every target and handles every event Chromium then sends in its Node
// process (each WebSocket frame included): CPU the page, the server and the compositor compete for on 2 cores.

import { spawn } from "node:child_process";
import fs from "node:fs";
import os from "node:os";
import path from "node:path";
import { createRequire } from "node:module";
import { CHROMIUM_ARGS, CHROMIUM_PATH, launchBrowser, newPage } from "../../tests/browser/helpers.mjs";

const require = createRequire(import.meta.url);
const CDP = require("chrome-remote-interface");

const sleep = (ms) => new Promise((resolve) => setTimeout(resolve, ms));

/** Chromium writes the port it listens on (--remote-debugging-port=0: any free one) into DevToolsActivePort. */
async function devToolsPort(profileDir, browser, timeoutMs = 30_000) {
  const file = path.join(profileDir, "DevToolsActivePort");
  for (const until = Date.now() + timeoutMs; Date.now() < until;) {
    if (browser.exitCode !== null) throw new Error(`${CHROMIUM_PATH} exited with code ${browser.exitCode}`);
    const port = fs.existsSync(file) ? Number(fs.readFileSync(file, "utf8").split("\n")[0]) : 0;
    if (port > 0) return port;
    await sleep(50);
  }
  throw new Error(`${CHROMIUM_PATH} did not open its DevTools port within ${timeoutMs / 1000} s`);
}

export async function cdpPage({ width = 1500, height = 1000, initScript } = {}) {
  const profileDir = fs.mkdtempSync(path.join(os.tmpdir(), "resetlab-bench-"));
  const browser = spawn(CHROMIUM_PATH, ["--headless", ...CHROMIUM_ARGS, "--remote-debugging-port=0",
    `--user-data-dir=${profileDir}`, "about:blank"], { stdio: "ignore" });
  let client = null;
  const close = async () => {
    if (browser.exitCode === null) {
      const exited = new Promise((resolve) => browser.once("exit", resolve));
      // Browser.close lets Chromium shut its helper processes down before it exits (they write to the profile)
      if (client) await client.Browser.close().catch(() => browser.kill());
      else browser.kill();
      await exited;
    }
    await client?.close().catch(() => undefined);
    await fs.promises.rm(profileDir, { recursive: true, force: true, maxRetries: 10, retryDelay: 100 });
  };
  try {
    client = await CDP({ port: await devToolsPort(profileDir, browser) });
  } catch (error) {
    await close();
    throw error;
  }
  const { Emulation, Input, Page, Runtime } = client;
  const problems = [];
  Runtime.consoleAPICalled(({ type, args }) => {
    if (type === "error") problems.push(`console.error: ${args.map((a) => a.value ?? a.description).join(" ")}`);
  });
  Runtime.exceptionThrown(({ exceptionDetails }) =>
    problems.push(`page error: ${exceptionDetails.exception?.description ?? exceptionDetails.text}`));
  await Runtime.enable();
  await Emulation.setDeviceMetricsOverride({ width, height, deviceScaleFactor: 1, mobile: false });
  await Emulation.setFocusEmulationEnabled({ enabled: true }); // a user's page has the focus
  if (initScript) await Page.addScriptToEvaluateOnNewDocument({ source: `(${initScript})()` });
  return {
    problems,
    close,
    async goto(url) {
      const { errorText } = await Page.navigate({ url });
      if (errorText) throw new Error(`${url}: ${errorText}`);
    },
    async evaluate(fn, arg) {
      const { result, exceptionDetails } = await Runtime.evaluate({
        expression: `(${fn})(${JSON.stringify(arg)})`, awaitPromise: true, returnByValue: true,
      });
      if (exceptionDetails) throw new Error(exceptionDetails.exception?.description ?? exceptionDetails.text);
      return result.value;
    },
    /** Input.dispatchMouseEvent: resolves once the page has taken the event. */
    mouse: (type, x, y, extra = {}) => Input.dispatchMouseEvent({ type, x, y, button: "left", ...extra }),
  };
}

export async function playwrightPage({ width = 1500, height = 1000, initScript } = {}) {
  const browser = await launchBrowser();
  const { page, context, problems } = await newPage(browser, { width, height });
  if (initScript) await page.addInitScript(initScript);
  const cdp = await context.newCDPSession(page);
  return {
    problems,
    close: () => browser.close(),
    goto: (url) => page.goto(url),
    evaluate: (fn, arg) => page.evaluate(fn, arg),
    mouse: (type, x, y, extra = {}) => cdp.send("Input.dispatchMouseEvent", { type, x, y, button: "left", ...extra }),
  };
}
