// Complex-response helpers, phase unwrapping and log-slider mapping. Nulls (undefined points, e.g. outside a
// measured FRF's range) pass through as nulls so uPlot draws gaps.

import type { ComplexSeries } from "./types";
import type { FrequencyUnit } from "./state";

export type Curve = (number | null)[];

const RAD_PER_HZ = 2 * Math.PI;

export function magnitudeDb(series: ComplexSeries): Curve {
  return series.re.map((re, i) => {
    const im = series.im[i];
    if (re === null || im === null) return null;
    const magnitude = Math.hypot(re, im);
    return magnitude > 0 ? 20 * Math.log10(magnitude) : null;
  });
}

/** Wrapped phase in degrees, (-180, 180]. */
export function phaseDeg(series: ComplexSeries): Curve {
  return series.re.map((re, i) => {
    const im = series.im[i];
    return re === null || im === null ? null : (Math.atan2(im, re) * 180) / Math.PI;
  });
}

/**
 * Unwrap a phase curve (degrees) along frequency: add multiples of 360° so no step between neighbouring
 * defined points exceeds 180°. Gaps (nulls) are kept; unwrapping continues across them. `anchorDeg`, when
 * given, shifts the whole curve by a multiple of 360° so its first point lies in (anchor−180, anchor+180].
 */
export function unwrapDeg(phase: Curve, anchorDeg?: number): Curve {
  const out: Curve = new Array(phase.length).fill(null);
  let previous: number | null = null;
  let offset = 0;
  for (let i = 0; i < phase.length; i++) {
    const value = phase[i];
    if (value === null) continue;
    if (previous === null) {
      if (anchorDeg !== undefined) offset = 360 * Math.round((anchorDeg - value) / 360);
    } else {
      const step = value + offset - previous;
      offset -= 360 * Math.round(step / 360);
    }
    const unwrapped = value + offset;
    out[i] = unwrapped;
    previous = unwrapped;
  }
  return out;
}

/** |S| = |1/(1+L)| in dB. */
export function sensitivityDb(loop: ComplexSeries): Curve {
  return loop.re.map((re, i) => {
    const im = loop.im[i];
    if (re === null || im === null) return null;
    const distance = Math.hypot(1 + re, im);
    return distance > 0 ? -20 * Math.log10(distance) : null;
  });
}

export function isIdenticallyZero(series: ComplexSeries | undefined): boolean {
  if (!series) return true;
  return series.re.every((re, i) => (re ?? 0) === 0 && (series.im[i] ?? 0) === 0);
}

// ---- units

export function radSToDisplay(wRadS: number, units: FrequencyUnit): number {
  return units === "hz" ? wRadS / RAD_PER_HZ : wRadS;
}

export function displayToRadS(value: number, units: FrequencyUnit): number {
  return units === "hz" ? value * RAD_PER_HZ : value;
}

export function freqHzToDisplay(freqHz: number, units: FrequencyUnit): number {
  return units === "hz" ? freqHz : freqHz * RAD_PER_HZ;
}

export function displayToFreqHz(value: number, units: FrequencyUnit): number {
  return units === "hz" ? value : value / RAD_PER_HZ;
}

export const unitLabel = (units: FrequencyUnit): string => (units === "hz" ? "Hz" : "rad/s");

// ---- sliders

/** Slider position in [0, steps] for `value` on a log scale between min and max (clamped). */
export function logSliderPosition(value: number, min: number, max: number, steps: number): number {
  const clamped = Math.min(Math.max(value, min), max);
  return Math.round((steps * Math.log(clamped / min)) / Math.log(max / min));
}

export function logSliderValue(position: number, min: number, max: number, steps: number): number {
  return min * Math.pow(max / min, position / steps);
}

export function linearSliderPosition(value: number, min: number, max: number, steps: number): number {
  const clamped = Math.min(Math.max(value, min), max);
  return Math.round((steps * (clamped - min)) / (max - min));
}

export function linearSliderValue(position: number, min: number, max: number, steps: number): number {
  return min + ((max - min) * position) / steps;
}

/** A short, exact-enough rendering for inputs and tables: 5 significant digits, no trailing zeros. */
export function formatNumber(value: number | null | undefined, significant = 5): string {
  if (value === null || value === undefined || !Number.isFinite(value)) return "—";
  if (value === 0) return "0";
  const magnitude = Math.abs(value);
  if (magnitude >= 1e6 || magnitude < 1e-4) return value.toExponential(significant - 1).replace(/\.?0+e/, "e");
  return String(Number(value.toPrecision(significant)));
}
