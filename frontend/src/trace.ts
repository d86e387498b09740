// Timestamps for the latency bench (bench/ui_latency.mjs) and the browser tests: window.__resetlabTrace, and the
// store revision last changed and drawn per channel on <body> (data-revision, data-drawn-<channel>).

import type { Submission } from "./scheduler";
import type { ChannelName } from "./session/session";
import type { Change } from "./store";
import type { SweepStep } from "./session/sweeps";

export interface Trace {
  changes: { revision: number; live: boolean; t: number }[];
  draws: { channel: ChannelName; revision: number; live: boolean; t: number }[];
  /** Main-thread time spent handling changes and drawing. */
  work: { task: string; ms: number; t: number }[];
  /** Answers of the live socket: the server's time and the round trip. */
  live: { path: string; serverMs: number; roundTripMs: number; t: number }[];
  /** Per chart: drag steps drawn over the kept base and uPlot redraws that made one (ui/overlay CurveOverlay). */
  overlays: Record<string, { overBase: number; newBase: number }>;
  /** Requests of the simulated closed-loop curves (session/sweeps), and whether a drag was on when each left. */
  sweeps: { controller: string; freqs: number; dragging: boolean; t: number }[];
}

declare global {
  interface Window {
    __resetlabTrace?: Trace;
  }
}

/** Entries kept per list (the oldest are dropped). */
const TRACE_LIMIT = 5000;

export const trace: Trace = { changes: [], draws: [], work: [], live: [], overlays: {}, sweeps: [] };

export function installTrace(): void {
  window.__resetlabTrace = trace;
}

function pushBounded<T>(list: T[], item: T): void {
  list.push(item);
  if (list.length > TRACE_LIMIT) list.splice(0, list.length - TRACE_LIMIT);
}

/** Run `fn` and record how long it took on the main thread. */
export function timed<T>(task: string, fn: () => T): T {
  const started = performance.now();
  try {
    return fn();
  } finally {
    pushBounded(trace.work, { task, ms: performance.now() - started, t: started });
  }
}

export function traceChange(change: Change): void {
  pushBounded(trace.changes, { revision: change.revision, live: change.live, t: performance.now() });
  document.body.dataset.revision = String(change.revision);
}

/** Channel `channel` has drawn the answer to `submission`. */
export function traceDraw(channel: ChannelName, submission: Submission<unknown>): void {
  // uPlot draws in a microtask; the frame after that is when the user sees it.
  requestAnimationFrame(() => {
    pushBounded(trace.draws, { channel, revision: submission.revision, live: submission.live, t: performance.now() });
    document.body.dataset[`drawn${channel[0].toUpperCase()}${channel.slice(1)}`] = String(submission.revision);
  });
}

export function traceLive(answer: { path: string; serverMs: number; roundTripMs: number }): void {
  pushBounded(trace.live, { ...answer, t: performance.now() });
}

export function traceSweep(step: SweepStep, dragging: boolean): void {
  pushBounded(trace.sweeps, { controller: step.id, freqs: step.freqHz.length, dragging, t: performance.now() });
}
