// Loop metrics read off the plotted grid (DOM-free): the loop phase anchored at the first gain crossover, the
// crossovers, phase and gain margins and peak |S| estimated between grid points, the frequency range the Bode
// plots open on, and the texts of the live margins strip.

import { formatNumber, freqHzToDisplay, magnitudeDb, phaseDeg, sensitivityDb, unitLabel, unwrapDeg, type Curve } from "./numeric";
import type { FrequencyUnit } from "./state";
import type { ComplexSeries } from "./types";

/**
 * The loop phase (degrees) unwrapped along frequency and shifted by a multiple of 360° so that at the first gain
 * crossover (the last grid point with |L| ≥ 1 before |L| < 1; else the first defined point) it lies in
 * (−360°, 0°] — the rule of the server's `loop_phase_deg` (core/loop.py unwrapped_phase_deg), for answers that do
 * not carry it (e.g. a measured FRF with points outside its span).
 */
export function anchoredPhaseDeg(loop: ComplexSeries): Curve {
  const phase = unwrapDeg(phaseDeg(loop));
  const magnitude = magnitudeDb(loop);
  let anchor = -1;
  for (let i = 0; i + 1 < magnitude.length; i++) {
    const a = magnitude[i];
    const b = magnitude[i + 1];
    if (a !== null && b !== null && a >= 0 && b < 0) {
      anchor = i;
      break;
    }
  }
  if (anchor < 0 || phase[anchor] === null) anchor = phase.findIndex((value) => value !== null);
  if (anchor < 0) return phase;
  const at = phase[anchor]!;
  const shift = at > 0 || at <= -360 ? -360 * Math.floor(at / 360 + 1 - 1e-12) : 0;
  return shift === 0 ? phase : phase.map((value) => (value === null ? null : value + shift));
}

/** The answer's anchored loop phase when it has one for every point, else the same rule applied here. */
export function loopPhaseDeg(result: { loop: ComplexSeries; loop_phase_deg?: (number | null)[] | null }): Curve {
  const server = result.loop_phase_deg;
  if (server && server.length === result.loop.re.length) return server;
  return anchoredPhaseDeg(result.loop);
}

export interface LoopMetrics {
  /** First gain crossover (Hz) and the phase margin there (°); null without a crossover. */
  crossoverHz: number | null;
  pmDeg: number | null;
  /** The loop phase (°, as plotted) at the first gain crossover. */
  crossoverPhaseDeg: number | null;
  /** The smallest upward gain margin (else the largest downward one), at its phase crossover; null: none. */
  gmDb: number | null;
  gmHz: number | null;
  /** Every phase crossover (the phase at an odd multiple of 180°): frequency and gain margin. */
  phaseCrossovers: { freqHz: number; gmDb: number; phaseDeg: number }[];
  peakSDb: number | null;
  peakSHz: number | null;
}

/** Linear interpolation parameter of level `level` between a and b. */
const fraction = (a: number, b: number, level: number) => (a === b ? 0 : (level - a) / (b - a));
/** The frequency a fraction t of the way from f0 to f1 on a log axis. */
const logBetween = (f0: number, f1: number, t: number) => f0 * Math.pow(f1 / f0, t);

/**
 * Margins of the loop from its values on the grid: crossovers where |L| crosses 0 dB and phase crossovers where
 * the (anchored, unwrapped) phase crosses an odd multiple of 180°, located by linear interpolation in
 * log frequency; peak |S| by a parabola through the grid's largest value and its neighbours. The server's
 * margins (the table) refine the same crossings on the loop itself.
 */
export function estimateMargins(freqHz: number[], magDb: Curve, phase: Curve, sDb: Curve): LoopMetrics {
  let crossoverHz: number | null = null;
  let pmDeg: number | null = null;
  let crossoverPhaseDeg: number | null = null;
  const phaseCrossovers: LoopMetrics["phaseCrossovers"] = [];
  for (let i = 0; i + 1 < freqHz.length; i++) {
    const m0 = magDb[i];
    const m1 = magDb[i + 1];
    const p0 = phase[i];
    const p1 = phase[i + 1];
    if (m0 === null || m1 === null || p0 === null || p1 === null) continue;
    if (crossoverHz === null && (m0 >= 0) !== (m1 >= 0)) {
      const t = fraction(m0, m1, 0);
      crossoverHz = logBetween(freqHz[i], freqHz[i + 1], t);
      crossoverPhaseDeg = p0 + t * (p1 - p0);
      pmDeg = ((((crossoverPhaseDeg + 180) % 360) + 540) % 360) - 180; // wrapped to [−180°, 180°)
      if (pmDeg === -180) pmDeg = 180;
    }
    // odd multiples of 180°: k where (p + 180) / 360 passes an integer
    const k0 = Math.floor((p0 + 180) / 360);
    const k1 = Math.floor((p1 + 180) / 360);
    if (k0 !== k1) {
      const level = 360 * Math.max(k0, k1) - 180;
      const t = fraction(p0, p1, level);
      phaseCrossovers.push({ freqHz: logBetween(freqHz[i], freqHz[i + 1], t), gmDb: -(m0 + t * (m1 - m0)),
        phaseDeg: level });
    }
  }
  const upward = phaseCrossovers.filter((c) => c.gmDb > 0);
  const chosen = upward.length
    ? upward.reduce((a, b) => (b.gmDb < a.gmDb ? b : a))
    : phaseCrossovers.reduce<LoopMetrics["phaseCrossovers"][number] | null>(
      (a, b) => (a === null || b.gmDb > a.gmDb ? b : a), null);
  const [peakSDb, peakSHz] = peakOf(freqHz, sDb);
  return { crossoverHz, pmDeg, crossoverPhaseDeg, gmDb: chosen?.gmDb ?? null, gmHz: chosen?.freqHz ?? null,
    phaseCrossovers, peakSDb, peakSHz };
}

/** Largest value of a curve and its frequency, refined by a parabola in log frequency through its neighbours. */
function peakOf(freqHz: number[], values: Curve): [number | null, number | null] {
  let best = -1;
  for (let i = 0; i < values.length; i++) {
    const value = values[i];
    if (value !== null && Number.isFinite(value) && (best < 0 || value > values[best]!)) best = i;
  }
  if (best < 0) return [null, null];
  const y1 = values[best]!;
  const y0 = values[best - 1];
  const y2 = values[best + 1];
  if (y0 === null || y0 === undefined || y2 === null || y2 === undefined) return [y1, freqHz[best]];
  const curvature = y0 - 2 * y1 + y2;
  if (!(curvature < 0)) return [y1, freqHz[best]];
  const offset = (0.5 * (y0 - y2)) / curvature; // in grid steps, within (−0.5, 0.5)
  const peak = y1 - 0.25 * (y0 - y2) * offset;
  const x0 = Math.log(freqHz[best]);
  const step = offset >= 0 ? Math.log(freqHz[best + 1]) - x0 : x0 - Math.log(freqHz[best - 1]);
  return [peak, Math.exp(x0 + offset * step)];
}

/** The margins of one analysis result from its loop (magnitude, anchored phase and |S| on the grid). */
export function loopMetrics(freqHz: number[], result: { loop: ComplexSeries; loop_phase_deg?: (number | null)[] | null }):
  LoopMetrics {
  return estimateMargins(freqHz, magnitudeDb(result.loop), loopPhaseDeg(result), sensitivityDb(result.loop));
}

// ---- the range the frequency plots open on

/** Decades shown below the lowest and above the highest crossover. */
export const FOCUS_DECADES_BELOW = 2;
export const FOCUS_DECADES_ABOVE = 1.5;

/** The nearest of 1, 2, 5 × 10^k at or below (down) / at or above (up) a positive value. */
export function nice125(value: number, direction: "down" | "up"): number {
  const exponent = Math.floor(Math.log10(value));
  const steps = [1, 2, 5, 10].map((m) => m * 10 ** exponent);
  const tolerance = 1e-9 * value;
  if (direction === "down") return [...steps].reverse().find((s) => s <= value + tolerance) ?? steps[0];
  return steps.find((s) => s >= value - tolerance) ?? steps[3];
}

/**
 * The frequency range (Hz) the Bode plots open on: from two decades below the lowest crossover of the shown
 * controllers to a decade and a half above the highest, rounded out to 1-2-5 values and clamped to `spanHz` (the
 * grid, or a measured FRF's span); the whole span when no controller crosses 0 dB or the span is a measured FRF's.
 */
export function defaultFocusHz(crossoversHz: (number | null)[], spanHz: [number, number], measured = false):
  [number, number] {
  const known = crossoversHz.filter((f): f is number => f !== null && Number.isFinite(f) && f > 0);
  if (measured || known.length === 0) return spanHz;
  const low = nice125(Math.min(...known) / 10 ** FOCUS_DECADES_BELOW, "down");
  const high = nice125(Math.max(...known) * 10 ** FOCUS_DECADES_ABOVE, "up");
  const from = Math.max(spanHz[0], low);
  const to = Math.min(spanHz[1], high);
  return from < to ? [from, to] : spanHz;
}

/** Keep `current` while every crossover lies inside it with a decade to spare each side; else `candidate`. */
export function keepFocus(current: [number, number] | null, candidate: [number, number],
  crossoversHz: (number | null)[]): [number, number] {
  if (current === null) return candidate;
  const known = crossoversHz.filter((f): f is number => f !== null && f > 0);
  const inside = known.every((f) => f >= current[0] * 10 && f <= current[1] / 10);
  return inside && known.length > 0 ? current : candidate;
}

/** The first and last frequencies where a curve is defined (a measured FRF's span on the grid), or null. */
export function definedSpanHz(freqHz: number[], values: Curve): [number, number] | null {
  const first = values.findIndex((v) => v !== null);
  if (first < 0) return null;
  let last = values.length - 1;
  while (values[last] === null) last--;
  return first < last ? [freqHz[first], freqHz[last]] : null;
}

// ---- texts of the live margins strip

export type LiveMetric = "crossover" | "pm" | "gm" | "peak_s";
export const LIVE_METRICS: readonly LiveMetric[] = ["crossover", "pm", "gm", "peak_s"];

/** What the strip shows per metric: never NaN; "none" without a crossover, "∞" without a phase crossover. */
export function liveMetricTexts(metrics: LoopMetrics | null, units: FrequencyUnit): Record<LiveMetric, string> {
  if (metrics === null) return { crossover: "—", pm: "—", gm: "—", peak_s: "—" };
  const finite = (value: number | null): value is number => value !== null && Number.isFinite(value);
  return {
    crossover: finite(metrics.crossoverHz)
      ? `${formatNumber(freqHzToDisplay(metrics.crossoverHz, units), 3)} ${unitLabel(units)}` : "none",
    pm: finite(metrics.pmDeg) ? `${metrics.pmDeg.toFixed(1)}°` : "—",
    gm: finite(metrics.gmDb) ? `${metrics.gmDb.toFixed(1)} dB` : "∞",
    peak_s: finite(metrics.peakSDb) ? `${metrics.peakSDb.toFixed(1)} dB` : "—",
  };
}
