// The simulated closed-loop frequency response (POST /api/closed_loop_check over a grid) of the shown controllers:
// requested only for a committed design while nothing else is computing (never during a drag), progressively (a
// coarse grid, then the rest of the full grid, controller by controller), and remembered per design. No DOM.

import type { api } from "../api";
import { LruCache } from "../memo";
import { plantSupportsTimeDomain, type DesignState } from "../state";
import type { ClosedLoopCheckPoint, ControllerRequest, ScenarioTarget } from "../types";
import { closedLoopCheckRequest, controllerRequests, designKey } from "./requests";

/** Points of the simulated curve: log-spaced from 1 Hz to 1 kHz, rounded to 4 significant digits. */
export const SWEEP_POINTS = 40;
export const SWEEP_GRID_HZ: readonly number[] = Array.from({ length: SWEEP_POINTS }, (_, i) =>
  Number((10 ** ((3 * i) / (SWEEP_POINTS - 1))).toPrecision(4)));
/** The coarse grid simulated first: every 4th point and the last. */
export const COARSE_GRID_HZ: readonly number[] = SWEEP_GRID_HZ.filter((_, i) => i % 4 === 0 || i === SWEEP_POINTS - 1);
/** The most frequencies one request carries (the route takes up to 200): small requests, so that a drag starting
 * meanwhile waits for little server work (one controller × 15 frequencies ≈ 70 ms). */
export const MAX_SWEEP_FREQS_PER_REQUEST = 15;
/** A controller whose lanes settle slowly (a point simulated longer than SLOW_SETTLE_S: the band-pass family's
 * hidden modes need up to about two minutes of simulated time) continues with at most SLOW_MAX_FREQS frequencies
 * per request, so that each request stays a fraction of a second of server work. */
export const SLOW_SETTLE_S = 10;
export const SLOW_MAX_FREQS = 2;
/** A sweep starts this long after the last hold ends (a release that is followed by another grab asks nothing). */
export const SWEEP_QUIET_MS = 400;
/** Designs × targets remembered, per controller. */
const CACHE_CONTROLLER_CURVES = 96;

/** One request of a sweep: one controller at some frequencies of the grid. */
export interface SweepStep {
  id: string;
  freqHz: number[];
}

export interface SweepProgress {
  /** Points simulated so far and the points of the whole sweep, for the shown controllers. */
  done: number;
  total: number;
  running: boolean;
}

export interface SweepOutput {
  /** New simulated points (or another design or target): redraw. */
  updated(): void;
  progress(progress: SweepProgress): void;
  /** Each request sent, for the trace (the bench checks none leaves during a drag). */
  sent?(step: SweepStep): void;
}

type Client = Pick<typeof api, "closedLoopCheck">;

/** The key of a controller's simulated curve: the design (as the closed-loop check keys it), target, controller. */
export const sweepKey = (design: DesignState, target: ScenarioTarget, id: string): string =>
  `${designKey(design)}|${target}|${id}`;

/**
 * The requests that complete the curves of `ids`, given the points each has: the coarse grid for every controller
 * first, then the rest of the grid, controller by controller, at most `maxFreqs` frequencies per request.
 */
export function sweepPlan(ids: readonly string[], has: (id: string) => ReadonlySet<number>,
  maxFreqs = MAX_SWEEP_FREQS_PER_REQUEST): SweepStep[] {
  const rest = SWEEP_GRID_HZ.filter((f) => !COARSE_GRID_HZ.includes(f));
  const steps: SweepStep[] = [];
  for (const stage of [COARSE_GRID_HZ, rest]) {
    for (const id of ids) {
      const known = has(id);
      const missing = stage.filter((f) => !known.has(f));
      for (let i = 0; i < missing.length; i += maxFreqs) steps.push({ id, freqHz: missing.slice(i, i + maxFreqs) });
    }
  }
  return steps;
}

/** The steps of `plan` for controller `id` split into requests of at most `maxFreqs` frequencies, in order. */
export function splitSteps(plan: readonly SweepStep[], id: string, maxFreqs: number): SweepStep[] {
  return plan.flatMap((step) => {
    if (step.id !== id || step.freqHz.length <= maxFreqs) return [step];
    const parts: SweepStep[] = [];
    for (let i = 0; i < step.freqHz.length; i += maxFreqs) parts.push({ id, freqHz: step.freqHz.slice(i, i + maxFreqs) });
    return parts;
  });
}

/** A band of frequencies where the resets per period differ from the two the HOSIDF assumes. */
export interface ResetBand {
  fromHz: number;
  toHz: number;
}

/**
 * The bands of `points` (ascending frequency) where the simulation did not reset twice per period (or was
 * unstable): each run of such points, extended halfway (geometrically) to its neighbours.
 */
export function resetBands(points: readonly ClosedLoopCheckPoint[]): ResetBand[] {
  const bands: ResetBand[] = [];
  let start = -1;
  points.forEach((point, i) => {
    const broken = !point.resets_as_assumed;
    if (broken && start < 0) start = i;
    const last = i === points.length - 1;
    if (start >= 0 && (!broken || last)) {
      const end = broken ? i : i - 1;
      const fromHz = start === 0 ? points[0].freq_hz : Math.sqrt(points[start - 1].freq_hz * points[start].freq_hz);
      const toHz = end === points.length - 1 ? points[end].freq_hz
        : Math.sqrt(points[end].freq_hz * points[end + 1].freq_hz);
      bands.push({ fromHz, toHz });
      start = -1;
    }
  });
  return bands;
}

export class ClosedLoopSweeps {
  private readonly cache = new LruCache<Map<number, ClosedLoopCheckPoint>>(CACHE_CONTROLLER_CURVES);
  private design: DesignState | null = null;
  private ids: readonly string[] = [];
  private target: ScenarioTarget = "reference";
  private held = true;
  private abort: AbortController | null = null;
  /** The sweep running: its design, target and controllers (as one key). */
  private runningKey = "";
  private quietTimer: ReturnType<typeof setTimeout> | null = null;

  constructor(private readonly client: Client, private readonly output: SweepOutput,
    private readonly quietMs = SWEEP_QUIET_MS) {}

  /**
   * The committed design and the controllers shown: their curves are completed when nothing holds the sweep. A
   * measured FRF plant has no model to simulate: no curves.
   */
  want(design: DesignState, ids: readonly string[]): void {
    this.design = design;
    this.ids = plantSupportsTimeDomain(design.plant) ? ids : [];
    this.output.updated();
    this.restart();
  }

  /** The closed-loop input the plot shows. */
  setTarget(target: ScenarioTarget): void {
    if (target === this.target) return;
    this.target = target;
    this.output.updated();
    this.restart();
  }

  /** Held (a drag, or other plots computing): nothing new is sent, and a running sweep stops after its request. */
  hold(held: boolean): void {
    if (held === this.held) return;
    this.held = held;
    if (this.quietTimer !== null) clearTimeout(this.quietTimer);
    this.quietTimer = null;
    if (held) this.stop();
    else if (this.quietMs <= 0) this.restart();
    else {
      this.quietTimer = setTimeout(() => {
        this.quietTimer = null;
        this.restart();
      }, this.quietMs);
    }
  }

  /** The simulated points of controller `id` for the wanted design and the target shown, ascending. */
  points(id: string): ClosedLoopCheckPoint[] {
    if (!this.design || !this.ids.includes(id)) return [];
    const known = this.cache.get(sweepKey(this.design, this.target, id));
    return known ? [...known.values()].sort((a, b) => a.freq_hz - b.freq_hz) : [];
  }

  get shownTarget(): ScenarioTarget {
    return this.target;
  }

  private curve(design: DesignState, target: ScenarioTarget, id: string): Map<number, ClosedLoopCheckPoint> {
    const key = sweepKey(design, target, id);
    let known = this.cache.get(key);
    if (!known) {
      known = new Map();
      this.cache.put(key, known);
    }
    return known;
  }

  private stop(): void {
    this.abort?.abort();
    this.abort = null;
    this.runningKey = "";
  }

  private restart(): void {
    const design = this.design;
    if (!design || this.held || this.quietTimer !== null) return;
    const key = JSON.stringify([designKey(design), this.target, this.ids]);
    if (key === this.runningKey) return;
    this.stop();
    this.runningKey = key;
    if (this.ids.length === 0) {
      this.output.progress({ done: 0, total: 0, running: false });
      return;
    }
    const abort = new AbortController();
    this.abort = abort;
    void this.run(design, this.target, this.ids, abort);
  }

  private progressOf(design: DesignState, target: ScenarioTarget, ids: readonly string[], running: boolean) {
    const done = ids.reduce((sum, id) => sum + this.curve(design, target, id).size, 0);
    this.output.progress({ done, total: ids.length * SWEEP_POINTS, running });
  }

  private async run(design: DesignState, target: ScenarioTarget, ids: readonly string[], abort: AbortController) {
    let plan = sweepPlan(ids, (id) => new Set(this.curve(design, target, id).keys()));
    const requests = new Map<string, ControllerRequest>(controllerRequests(ids, design).map((c) => [c.preset, c]));
    this.progressOf(design, target, ids, plan.length > 0);
    while (plan.length) {
      const step = plan[0];
      plan = plan.slice(1);
      if (abort.signal.aborted) return;
      this.output.sent?.(step);
      try {
        const response = await this.client.closedLoopCheck(
          closedLoopCheckRequest(design, [requests.get(step.id)!], step.freqHz, target), abort.signal);
        const curve = this.curve(design, target, step.id);
        const points = response.results[0]?.points ?? [];
        for (const point of points) curve.set(point.freq_hz, point);
        if (points.some((point) => (point.settled_s ?? 0) > SLOW_SETTLE_S)) plan = splitSteps(plan, step.id, SLOW_MAX_FREQS);
      } catch {
        if (!abort.signal.aborted) this.runningKey = ""; // a failed request: the next commit tries again
        break;
      }
      if (abort.signal.aborted) return;
      this.output.updated();
      this.progressOf(design, target, ids, true);
    }
    if (this.abort === abort) {
      this.abort = null;
      this.progressOf(design, target, ids, false);
    }
  }
}
