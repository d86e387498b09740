// What the time plots say about how they were simulated, and the sine plot's steady-state y-range. No DOM.

import { formatNumber } from "./numeric";
import type { ScenarioState } from "./state";

/** Periods of the sine at the end of the run whose extent sets the steady-state y-range. */
export const STEADY_PERIODS = 3;
/** At most this fraction of the run counts as the steady state (a short run: its second half). */
export const STEADY_MAX_FRACTION = 0.5;
/** Margin above and below the steady-state extent, as a fraction of it. */
export const STEADY_MARGIN = 0.1;

const nm = (valueUm: number) => `${formatNumber(valueUm * 1000, 4)} nm`;

/** The measurement chain in words: "encoder 100 nm, noise off", "encoder off, noise 10 nm RMS". */
export function measurementCaption(scenario: Pick<ScenarioState, "quantization" | "quantizationUm" |
  "measurementNoise" | "measurementNoiseUm">): string {
  const encoder = scenario.quantization ? `encoder ${nm(scenario.quantizationUm)}` : "encoder quantisation off";
  const noise = scenario.measurementNoise ? `noise ${nm(scenario.measurementNoiseUm)} RMS` : "noise off";
  return `${encoder}, ${noise}`;
}

/**
 * The y-range of the steady state: the extent of the shown curves over the last STEADY_PERIODS periods (at most
 * STEADY_MAX_FRACTION of the run) with a STEADY_MARGIN margin; null when nothing is shown there.
 */
export function steadyRange(timeS: readonly number[], curves: readonly (readonly (number | null | undefined)[])[],
  sineFreqHz: number): [number, number] | null {
  const n = timeS.length;
  if (n < 2 || !(sineFreqHz > 0)) return null;
  const start = timeS[0];
  const end = timeS[n - 1];
  const windowS = Math.min(STEADY_PERIODS / sineFreqHz, STEADY_MAX_FRACTION * (end - start));
  const from = end - windowS;
  let low = Infinity;
  let high = -Infinity;
  for (const values of curves) {
    for (let i = n - 1; i >= 0 && timeS[i] >= from; i--) {
      const value = values[i];
      if (value === null || value === undefined || !Number.isFinite(value)) continue;
      if (value < low) low = value;
      if (value > high) high = value;
    }
  }
  if (low === Infinity) return null;
  const span = high - low;
  const pad = span > 0 ? STEADY_MARGIN * span : Math.max(Math.abs(high) * STEADY_MARGIN, 1e-6);
  return [low - pad, high + pad];
}
