import { describe, expect, it } from "vitest";
import {
  ClosedLoopSweeps, COARSE_GRID_HZ, resetBands, SLOW_MAX_FREQS, SLOW_SETTLE_S, SWEEP_GRID_HZ, SWEEP_QUIET_MS, sweepPlan,
  type SweepProgress,
} from "../src/session/sweeps";
import { Session } from "../src/session/session";
import { defaultDesign, specFromPresets } from "../src/state";
import { DesignStore } from "../src/store";
import type {
  AnalyzeRequest, AnalyzeResponse, ClosedLoopCheckPoint, ClosedLoopCheckRequest, ClosedLoopCheckResponse,
} from "../src/types";
import { CHECK_POINT_REST, NO_MARGINS, PRESETS, RESULT_REST } from "./fixtures";

const IDS = PRESETS.controllers.map((c) => c.id);
const tick = () => new Promise((resolve) => setTimeout(resolve, 0));
const quiet = () => new Promise((resolve) => setTimeout(resolve, SWEEP_QUIET_MS + 50));
const settle = async () => {
  for (let i = 0; i < 200; i++) await tick();
};

function point(freqHz: number, resets: number): ClosedLoopCheckPoint {
  return { freq_hz: freqHz, predicted_peak_db: -10, simulated_peak_db: -8, deviation_db: 2, resets_per_period: resets,
    resets_as_assumed: Math.abs(resets - 2) < 0.05, sim_freq_hz: freqHz, ...CHECK_POINT_REST };
}

/** A check server: PI(CI)D resets 10 times per period below 50 Hz, every other controller twice; C(IbHPF)'s lanes
 * settle slowly below 12 Hz. */
function checkServer() {
  const requests: ClosedLoopCheckRequest[] = [];
  const closedLoopCheck = (body: ClosedLoopCheckRequest): Promise<ClosedLoopCheckResponse> => {
    requests.push(body);
    return Promise.resolve({ assumption: "two resets", target: body.target ?? "reference",
      results: body.controllers.map((c) => ({ id: c.preset, name: c.preset,
        points: body.freq_hz.map((f) => ({ ...point(f, c.preset === "picid" && f < 50 ? 10 : 2),
          settled_s: c.preset === "c_ibhpf" && f < 12 ? SLOW_SETTLE_S + 90 : 1 })) })) });
  };
  return { requests, closedLoopCheck };
}

describe("the sweep grid and plan", () => {
  it("has 40 log-spaced points from 1 Hz to 1 kHz and a coarse subset", () => {
    expect(SWEEP_GRID_HZ).toHaveLength(40);
    expect(SWEEP_GRID_HZ[0]).toBe(1);
    expect(SWEEP_GRID_HZ[39]).toBe(1000);
    expect(COARSE_GRID_HZ.length).toBe(11);
    expect(COARSE_GRID_HZ.every((f) => SWEEP_GRID_HZ.includes(f))).toBe(true);
  });

  it("asks the coarse grid of every controller first, then the rest, only for the missing points", () => {
    const plan = sweepPlan(["a", "b"], (id) => new Set(id === "b" ? COARSE_GRID_HZ : []), 12);
    expect(plan[0]).toEqual({ id: "a", freqHz: [...COARSE_GRID_HZ] });
    expect(plan.slice(1).every((step) => step.freqHz.every((f) => !COARSE_GRID_HZ.includes(f)))).toBe(true);
    expect(plan.filter((step) => step.id === "b").flatMap((step) => step.freqHz)).toHaveLength(29);
    expect(plan.every((step) => step.freqHz.length <= 12)).toBe(true);
    expect(sweepPlan(["a"], () => new Set(SWEEP_GRID_HZ))).toEqual([]);
  });

  it("shades the runs of points that do not reset twice per period, halfway to their neighbours", () => {
    const points = [point(1, 10), point(4, 8), point(16, 2), point(64, 6), point(256, 2)];
    expect(resetBands(points)).toEqual([{ fromHz: 1, toHz: 8 }, { fromHz: 32, toHz: 128 }]);
    expect(resetBands([point(1, 2), point(100, 3)])).toEqual([{ fromHz: 10, toHz: 100 }]);
    expect(resetBands([point(1, 2)])).toEqual([]);
  });
});

describe("ClosedLoopSweeps", () => {
  const design = defaultDesign(specFromPresets(PRESETS));

  function sweeps() {
    const server = checkServer();
    const progress: SweepProgress[] = [];
    let updates = 0;
    const sweeps = new ClosedLoopSweeps(server, { updated: () => updates++, progress: (p) => progress.push(p) }, 0);
    return { sweeps, server, progress, updates: () => updates };
  }

  it("sends nothing while held; once released completes the curves, coarse grid first", async () => {
    const { sweeps: s, server, progress } = sweeps();
    s.want(design, ["picid", "pid"]);
    await settle();
    expect(server.requests).toHaveLength(0);
    s.hold(false);
    await settle();
    expect(server.requests[0].freq_hz).toEqual([...COARSE_GRID_HZ]);
    expect(server.requests[1].freq_hz).toEqual([...COARSE_GRID_HZ]);
    expect(server.requests.map((r) => r.controllers[0].preset).slice(0, 2)).toEqual(["picid", "pid"]);
    expect(s.points("picid").map((p) => p.freq_hz)).toEqual([...SWEEP_GRID_HZ]);
    expect(progress.at(-1)).toEqual({ done: 80, total: 80, running: false });
    expect(resetBands(s.points("picid"))[0].fromHz).toBe(1);
  });

  it("a controller that settles slowly continues in small requests; the others keep theirs", async () => {
    const { sweeps: s, server } = sweeps();
    s.want(design, ["c_ibhpf", "pid"]);
    s.hold(false);
    await settle();
    const sizes = (id: string) => server.requests.filter((r) => r.controllers[0].preset === id).map((r) => r.freq_hz.length);
    expect(sizes("c_ibhpf")[0]).toBe(COARSE_GRID_HZ.length); // nothing known before its first answer
    expect(Math.max(...sizes("c_ibhpf").slice(1))).toBe(SLOW_MAX_FREQS);
    expect(Math.max(...sizes("pid"))).toBeGreaterThan(SLOW_MAX_FREQS);
    expect(s.points("c_ibhpf").map((p) => p.freq_hz)).toEqual([...SWEEP_GRID_HZ]);
  });

  it("remembers each design: coming back to it sends nothing", async () => {
    const { sweeps: s, server } = sweeps();
    s.hold(false);
    s.want(design, ["picid"]);
    await settle();
    const sent = server.requests.length;
    const other = { ...design, params: { ...design.params, k_p: 2 } };
    s.want(other, ["picid"]);
    await settle();
    expect(server.requests.length).toBeGreaterThan(sent);
    expect(server.requests.at(-1)!.controllers[0].params.k_p).toBe(2);
    const afterOther = server.requests.length;
    s.want(design, ["picid"]);
    await settle();
    expect(server.requests.length).toBe(afterOther);
    expect(s.points("picid")).toHaveLength(40);
  });

  it("a hold stops the sweep after the request in flight; the release asks only for what is missing", async () => {
    const { sweeps: s, server } = sweeps();
    s.want(design, ["picid"]);
    s.hold(false);
    s.hold(true); // the first request has left
    await settle();
    expect(server.requests).toHaveLength(1);
    s.hold(false);
    await settle();
    const asked = server.requests.flatMap((r) => r.freq_hz);
    expect(new Set(asked).size).toBe(asked.length);
    expect(s.points("picid")).toHaveLength(40);
  });

  it("a measured FRF plant has no curves and asks nothing", async () => {
    const { sweeps: s, server } = sweeps();
    s.hold(false);
    s.want({ ...design, plant: { kind: "frd", name: "measured", freqHz: [1, 2], re: [1, 1], im: [0, 0] } }, ["picid"]);
    await settle();
    expect(server.requests).toHaveLength(0);
    expect(s.points("picid")).toEqual([]);
  });

  it("starts a quiet while after the last hold; a hold within it sends nothing", async () => {
    const server = checkServer();
    const s = new ClosedLoopSweeps(server, { updated: () => undefined, progress: () => undefined }, 30);
    s.want(design, ["picid"]);
    s.hold(false);
    await tick();
    s.hold(true);
    await new Promise((resolve) => setTimeout(resolve, 50));
    expect(server.requests).toHaveLength(0);
    s.hold(false);
    await new Promise((resolve) => setTimeout(resolve, 50));
    await settle();
    expect(s.points("picid")).toHaveLength(40);
  });

  it("the disturbance is another curve", async () => {
    const { sweeps: s, server } = sweeps();
    s.hold(false);
    s.want(design, ["picid"]);
    await settle();
    s.setTarget("disturbance");
    expect(s.points("picid")).toEqual([]);
    await settle();
    expect(server.requests.at(-1)!.target).toBe("disturbance");
    expect(s.points("picid")).toHaveLength(40);
  });
});

describe("the session's sweeps", () => {
  it("start after the committed analysis, for the shown controllers, and never during a drag", async () => {
    const store = new DesignStore(defaultDesign(specFromPresets(PRESETS)));
    const server = checkServer();
    const analyze = (body: AnalyzeRequest): Promise<AnalyzeResponse> => Promise.resolve({ freq_hz: [1, 10],
      results: body.controllers.map((c) => ({ id: c.preset, name: c.preset, gain_scale: 1,
        df: { re: [1, 1], im: [0, 0] }, hosidf: {}, loop: { re: [1, 1], im: [0, 0] },
        margins: body.margins === false ? null : NO_MARGINS, ...RESULT_REST })) });
    const client = { analyze, closedLoopCheck: server.closedLoopCheck,
      simulate: () => Promise.resolve({ fs_hz: 1, results: [] }), stability: () => Promise.resolve({ results: [] }) };
    const session = new Session(IDS, store, client, { analysisReady: () => undefined, simulationReady: () => undefined,
      issues: () => undefined, busy: () => undefined, onScreen: () => true, timed: (_t, fn) => fn() },
    { show: () => undefined, stale: () => undefined, busy: () => undefined },
    { updated: () => undefined, progress: () => undefined });
    store.subscribe((design, change) => session.onChange(design, change));
    store.setVisible("pid", false);
    session.start(store.state, store.revision);
    await settle();
    await quiet();
    await settle();
    const shown = new Set(server.requests.map((r) => r.controllers[0].preset));
    expect(shown.has("pid")).toBe(false);
    expect(shown.has("picid")).toBe(true);
    const before = server.requests.length;
    store.update({ params: { ...store.state.params, k_p: 4 } }, { live: true });
    await settle();
    store.update({ params: { ...store.state.params, k_p: 4.5 } }, { live: true });
    await settle();
    expect(server.requests.length).toBe(before);
    store.commit();
    await settle();
    await quiet();
    await settle();
    expect(server.requests.length).toBeGreaterThan(before);
    expect(server.requests.at(-1)!.controllers[0].params.k_p).toBe(4.5);
  });
});
