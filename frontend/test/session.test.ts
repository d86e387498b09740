import { afterEach, describe, expect, it, vi } from "vitest";
import { Session, type SessionView } from "../src/session/session";
import { designKey, LIVE_DURATION_S, MAX_TIME_POINTS, LIVE_MAX_TIME_POINTS } from "../src/session/requests";
import { defaultDesign, specFromPresets } from "../src/state";
import { DesignStore } from "../src/store";
import type { AnalyzeRequest, AnalyzeResponse, SimulateRequest, SimulateResponse, StabilityRequest } from "../src/types";
import { METRICS, NO_MARGINS, PRESETS, RESULT_REST } from "./fixtures";

const IDS = PRESETS.controllers.map((c) => c.id);
/** Which parameter (besides k_p) each fake controller's response depends on. */
const ENTERS: Record<string, string> = { cglp_pi2d: "w_r_rad_s", pi2d: "w_i2_rad_s" };

/** A server whose controllers' responses depend on k_p and their own parameter (ENTERS), answered at once. */
function fakeClient() {
  const analyses: AnalyzeRequest[] = [];
  const simulations: SimulateRequest[] = [];
  const stability: StabilityRequest[] = [];
  const client = {
    analyze: (body: AnalyzeRequest): Promise<AnalyzeResponse> => {
      analyses.push(body);
      return Promise.resolve({ freq_hz: [1, 10], results: body.controllers.map((c) => {
        const value = Number(c.params.k_p) + Number(ENTERS[c.preset] ? c.params[ENTERS[c.preset]] : 0);
        return { id: c.preset, name: c.preset, gain_scale: 1, df: { re: [value, value], im: [0, 0] }, hosidf: {},
          loop: { re: [value, value], im: [0, 0] }, margins: body.margins === false ? null : NO_MARGINS, ...RESULT_REST };
      }) });
    },
    simulate: (body: SimulateRequest): Promise<SimulateResponse> => {
      simulations.push(body);
      return Promise.resolve({ fs_hz: body.fs_hz, results: body.controllers.map((c) => ({ id: c.preset, name: c.preset,
        stable: true, gain_scale: 1, metrics: METRICS, t_s: [0, 1], y: [0, 1] })) });
    },
    stability: (body: StabilityRequest) => {
      stability.push(body);
      return Promise.resolve({ results: [] });
    },
  };
  return { client, analyses, simulations, stability };
}

const tick = () => new Promise((resolve) => setTimeout(resolve, 0));

function harness(onScreen = true) {
  const store = new DesignStore(defaultDesign(specFromPresets(PRESETS)));
  const server = fakeClient();
  const drawn: string[] = [];
  const view: SessionView = {
    analysisReady: () => drawn.push("analyze"),
    simulationReady: (name) => drawn.push(name),
    issues: () => undefined,
    busy: () => undefined,
    onScreen: () => onScreen,
    timed: (_task, fn) => fn(),
  };
  const session = new Session(IDS, store, server.client, view,
    { show: () => undefined, stale: () => undefined, busy: () => undefined });
  store.subscribe((design, change) => session.onChange(design, change));
  session.start(store.state, store.revision);
  return { store, session, drawn, ...server };
}

afterEach(() => {
  vi.useRealTimers();
});

describe("Session", () => {
  it("opens with a full analysis of every controller, the stability test, then the three time plots", async () => {
    const { analyses, simulations, stability, drawn } = harness();
    expect(analyses).toHaveLength(1);
    expect(analyses[0].controllers.map((c) => c.preset)).toEqual(IDS);
    expect(analyses[0].closed_loop).toBeUndefined();
    expect(stability).toHaveLength(1);
    await tick();
    expect(drawn.slice(0, 1)).toEqual(["analyze"]);
    const full = simulations.filter((s) => s.max_points === MAX_TIME_POINTS);
    expect(full.map((s) => [s.scenario.kind, s.signals])).toEqual([["step", ["y"]], ["sine", ["e"]],
      ["noise", ["cumulative_psd"]]]);
    expect(full.every((s) => s.controllers.length === IDS.length)).toBe(true);
  });

  it("simulates in the background the short horizons a drag of the plots on screen will ask for", async () => {
    const { simulations } = harness(true);
    await tick();
    await tick();
    const prefetched = simulations.filter((s) => s.max_points === LIVE_MAX_TIME_POINTS);
    expect(prefetched.map((s) => [s.scenario.kind, s.scenario.duration_s])).toEqual([["step", LIVE_DURATION_S.step],
      ["sine", LIVE_DURATION_S.sine]]);
    expect(harness(false).simulations.filter((s) => s.max_points === LIVE_MAX_TIME_POINTS)).toEqual([]);
  });

  it("asks only for the controllers a dragged parameter enters, once it has learned them", async () => {
    const { store, session, analyses } = harness();
    await tick();
    const w = Number(store.state.params.w_r_rad_s);
    store.setParam("w_r_rad_s", w * 1.1); // a committed change of w_r alone: learn what it enters
    await tick();
    analyses.length = 0;
    store.setParam("w_r_rad_s", w * 1.2, { live: true });
    expect(analyses).toHaveLength(1);
    expect(analyses[0].controllers.map((c) => c.preset)).toEqual(["cglp_pi2d"]);
    expect([analyses[0].closed_loop, analyses[0].margins]).toEqual([false, false]);
    const before = session.analysis!;
    await tick();
    // the other controllers' results are the same objects (their curves and paths are reused)
    const after = session.analysis!;
    expect(after.results.filter((r) => r.id !== "cglp_pi2d").every((r, i) => r === before.results[i])).toBe(true);
    expect(after.results.find((r) => r.id === "cglp_pi2d")!.margins).not.toBeNull(); // kept from the full answer
    expect(session.changing("w_r_rad_s")).toEqual(["cglp_pi2d"]);
    expect(session.changing("w_i_rad_s")).toBeNull();
  });

  it("answers a drag back over visited positions from its live answers, without a request", async () => {
    const { store, analyses } = harness();
    await tick();
    const w = Number(store.state.params.w_r_rad_s);
    store.setParam("w_r_rad_s", w * 1.1);
    await tick();
    store.setParam("w_r_rad_s", w * 1.2, { live: true });
    await tick();
    store.setParam("w_r_rad_s", w * 1.3, { live: true });
    await tick();
    const sent = analyses.length;
    store.setParam("w_r_rad_s", w * 1.2, { live: true });
    await tick();
    expect(analyses).toHaveLength(sent);
  });

  it("simulates again only the controllers whose analysed response changed", async () => {
    const { store, simulations } = harness(false);
    await tick();
    await tick();
    simulations.length = 0;
    store.setParam("w_r_rad_s", Number(store.state.params.w_r_rad_s) * 1.1);
    await tick();
    await tick();
    expect(simulations.map((s) => s.controllers.map((c) => c.preset))).toEqual([["cglp_pi2d"], ["cglp_pi2d"],
      ["cglp_pi2d"]]);
  });

  it("draws a scenario it has simulated before from the cache", async () => {
    const { store, simulations, drawn } = harness(false);
    await tick();
    const sineFreqHz = store.state.scenario.sineFreqHz;
    store.update({ scenario: { ...store.state.scenario, sineFreqHz: 2 * sineFreqHz } });
    await tick();
    simulations.length = 0;
    drawn.length = 0;
    store.update({ scenario: { ...store.state.scenario, sineFreqHz } });
    await tick();
    expect(simulations).toEqual([]);
    expect(drawn).toEqual(["step", "sine", "noise"]);
  });

  it("while dragging, asks for the time plots at most every 100 ms", async () => {
    vi.useFakeTimers({ toFake: ["setTimeout", "clearTimeout", "performance"] });
    const { store, simulations } = harness(true);
    await vi.advanceTimersByTimeAsync(1000);
    const w = Number(store.state.params.w_r_rad_s);
    store.setParam("w_r_rad_s", w * 1.1);
    await vi.advanceTimersByTimeAsync(1000);
    simulations.length = 0;
    const positions = [1.11, 1.12, 1.13, 1.14].map((factor) => w * factor);
    for (const position of positions) { // a step every 20 ms
      store.setParam("w_r_rad_s", position, { live: true });
      await vi.advanceTimersByTimeAsync(20);
    }
    // the first step's at once, then, 100 ms later, one for the latest design
    expect(simulations.filter((s) => s.scenario.kind === "step")).toHaveLength(1);
    await vi.advanceTimersByTimeAsync(30);
    const steps = simulations.filter((s) => s.scenario.kind === "step");
    expect(steps).toHaveLength(2);
    expect(steps[1].controllers[0].params.w_r_rad_s).toBe(positions[3]);
    expect(simulations.every((s) => s.max_points === LIVE_MAX_TIME_POINTS)).toBe(true);
  });

  it("stops the time plots for a measured FRF, and tests stability once per design", async () => {
    const { store, simulations, stability } = harness();
    await tick();
    simulations.length = 0;
    store.update({ plant: { kind: "frd", name: "m", freqHz: [1, 10], re: [1, 1], im: [0, 0] } });
    await tick();
    expect(simulations).toEqual([]);
    expect(stability).toHaveLength(1); // a FRF has no model to test: nothing sent
    store.update({ plant: { kind: "stage" } });
    store.update({ units: "rad_s" }); // not a design change
    expect(stability).toHaveLength(2);
  });
});

describe("designKey", () => {
  it("is the plant and the parameters, nothing else the design shows", () => {
    const design = defaultDesign(specFromPresets(PRESETS));
    expect(designKey({ ...design, units: "rad_s", harmonicN: 5 })).toBe(designKey(design));
    expect(designKey({ ...design, params: { ...design.params, k_p: 1 } })).not.toBe(designKey(design));
  });
});
