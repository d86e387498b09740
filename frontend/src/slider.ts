// The range a parameter's slider spans: about two decades around the value for frequencies and gains (log scale,
// re-centred when the value leaves it or a drag ends), the whole range for a bounded ratio such as γ (linear).
// Fine steps: Shift divides a drag's motion, a key step and a wheel notch by FINE_FACTOR. No DOM.

import { isLogScale } from "./state";
import type { ParamSpec } from "./types";

/** Decades a log slider spans around its value. */
export const WINDOW_DECADES = 2;
/** Log sliders: positions per decade (a step of 1/100 decade, 2.3 %). */
export const POSITIONS_PER_DECADE = 100;
/** Linear sliders: positions over the whole range. */
export const LINEAR_POSITIONS = 198;
/** Shift: this many times finer. */
export const FINE_FACTOR = 10;
/** Positions per wheel notch, and per PageUp/PageDown. */
export const WHEEL_POSITIONS = 2;
export const PAGE_POSITIONS = 10;

export interface SliderWindow {
  log: boolean;
  /** The values at the slider's ends. */
  low: number;
  high: number;
  /** Positions 0 … steps. */
  steps: number;
}

const finiteOr = (value: number | null | undefined, fallback: number) =>
  value !== null && value !== undefined && Number.isFinite(value) ? value : fallback;

/** The slider's span for `value`: two decades centred on it (inside the parameter's bounds), or the whole range. */
export function sliderWindow(spec: ParamSpec, value: number): SliderWindow {
  const min = finiteOr(spec.min, 0);
  const max = finiteOr(spec.max, 1);
  if (!isLogScale(spec)) return { log: false, low: min, high: max, steps: LINEAR_POSITIONS };
  const half = Math.pow(10, WINDOW_DECADES / 2);
  const centre = Math.min(Math.max(Number.isFinite(value) && value > 0 ? value : finiteOr(spec.value as number, min), min), max);
  let low = centre / half;
  let high = centre * half;
  if (low < min) {
    low = min;
    high = Math.min(max, min * half * half);
  } else if (high > max) {
    high = max;
    low = Math.max(min, max / (half * half));
  }
  return { log: true, low, high, steps: Math.round(POSITIONS_PER_DECADE * Math.log10(high / low)) };
}

/** Whether `value` lies within the slider's span. */
export function inWindow(window: SliderWindow, value: number): boolean {
  return value >= window.low * (1 - 1e-12) && value <= window.high * (1 + 1e-12);
}

/** The slider position (0 … steps, fractional) of `value`, clamped to the span. */
export function positionOf(window: SliderWindow, value: number): number {
  const clamped = Math.min(Math.max(value, window.low), window.high);
  return window.log
    ? (window.steps * Math.log(clamped / window.low)) / Math.log(window.high / window.low)
    : (window.steps * (clamped - window.low)) / (window.high - window.low);
}

/** The value at slider position `position`. */
export function valueAt(window: SliderWindow, position: number): number {
  const t = position / window.steps;
  return window.log ? window.low * Math.pow(window.high / window.low, t) : window.low + (window.high - window.low) * t;
}

/** 6 significant digits: what a slider sets (the numeric entry takes any precision). */
export const sliderRounded = (value: number): number => Number(value.toPrecision(6));

/**
 * `value` moved by `positions` slider positions (fractional: fine steps), kept within the parameter's bounds (not
 * the slider's span: a key or wheel step past the end of the span moves the span).
 */
export function nudge(spec: ParamSpec, window: SliderWindow, value: number, positions: number): number {
  const min = finiteOr(spec.min, -Infinity);
  const max = finiteOr(spec.max, Infinity);
  const moved = window.log
    ? value * Math.pow(window.high / window.low, positions / window.steps)
    : value + ((window.high - window.low) * positions) / window.steps;
  return Math.min(Math.max(sliderRounded(moved), min), max);
}

/** Positions a key press moves the slider (Shift: fine), or null for keys the slider leaves to the browser. */
export function keyPositions(key: string, shift: boolean): number | null {
  const scale = shift ? 1 / FINE_FACTOR : 1;
  switch (key) {
    case "ArrowRight":
    case "ArrowUp":
      return scale;
    case "ArrowLeft":
    case "ArrowDown":
      return -scale;
    case "PageUp":
      return PAGE_POSITIONS * scale;
    case "PageDown":
      return -PAGE_POSITIONS * scale;
    default:
      return null;
  }
}

/** Positions one wheel event moves the slider: up/away increases; Shift: fine. */
export function wheelPositions(deltaY: number, deltaX: number, shift: boolean): number {
  // with Shift held, some platforms turn a vertical wheel into a horizontal one
  const delta = deltaY !== 0 ? deltaY : deltaX;
  if (delta === 0) return 0;
  return -Math.sign(delta) * WHEEL_POSITIONS * (shift ? 1 / FINE_FACTOR : 1);
}

/**
 * The value a drag gives at slider position `position`: from an anchor (where the thumb was when the drag or the
 * current Shift state began) by the positions moved since, FINE_FACTOR times slower with Shift.
 */
export function dragValue(spec: ParamSpec, window: SliderWindow, anchor: { position: number; value: number },
  position: number, fine: boolean): number {
  const moved = position - anchor.position;
  return nudge(spec, window, anchor.value, fine ? moved / FINE_FACTOR : moved);
}
