// Tuning CgLp for the vibration spectrum (POST /api/tune, polled at GET /api/tune/{id}): the form's fields and
// their limits (those of the API's TuneRequest), the tried designs as scatter data, and whether a result still
// fits the design it was computed for.

import { radSToDisplay } from "./numeric";
import type { FrequencyUnit, ParamValue } from "./state";
import type { TunePoint, TuneStatus } from "./types";

export type TuneField = "pm_floor_deg" | "rms" | "duration_s" | "seed" | "maxiter" | "popsize";

export interface TuneFieldSpec {
  name: TuneField;
  /** What the form calls it, without the unit. */
  label: string;
  /** Its unit as the form shows it ("" when it has none). */
  unit: string;
  value: number;
  /** Inclusive bounds unless `exclusive` says otherwise. */
  min: number;
  max: number;
  exclusiveMin?: boolean;
  exclusiveMax?: boolean;
  integer?: boolean;
  step: string;
  title: string;
}

export const TUNE_FIELDS: readonly TuneFieldSpec[] = [
  { name: "pm_floor_deg", label: "PM floor", unit: "°", value: 25, min: 0, max: 90, exclusiveMin: true,
    exclusiveMax: true, step: "any", title: "designs whose DF phase margin is below this are infeasible" },
  { name: "rms", label: "disturbance rms", unit: "V", value: 0.01, min: 0, max: 1000, exclusiveMin: true, step: "any",
    title: "rms of the band-limited noise at the plant input" },
  { name: "duration_s", label: "duration", unit: "s", value: 10, min: 1, max: 30, step: "any",
    title: "simulated time per candidate design" },
  { name: "seed", label: "seed", unit: "", value: 0, min: 0, max: 4294967295, integer: true, step: "1",
    title: "seed of the noise record and the optimiser" },
  { name: "maxiter", label: "maxiter", unit: "", value: 8, min: 1, max: 20, integer: true, step: "1",
    title: "differential-evolution generations" },
  { name: "popsize", label: "popsize", unit: "", value: 6, min: 3, max: 15, integer: true, step: "1",
    title: "population size factor of differential evolution" },
];

/** The field's label with its unit, as the form shows it: "PM floor (°)". */
export const fieldLabel = (spec: TuneFieldSpec): string => (spec.unit ? `${spec.label} (${spec.unit})` : spec.label);

const withUnit = (spec: TuneFieldSpec, value: number): string =>
  spec.unit === "°" ? `${value}°` : spec.unit ? `${value} ${spec.unit}` : String(value);

/** The field's allowed values in words: "greater than 0° and less than 90°", "a whole number from 1 to 20". */
export function fieldRange(spec: TuneFieldSpec): string {
  const low = `${spec.exclusiveMin ? "greater than" : "at least"} ${withUnit(spec, spec.min)}`;
  const high = `${spec.exclusiveMax ? "less than" : "at most"} ${withUnit(spec, spec.max)}`;
  if (spec.integer) return `a whole number from ${withUnit(spec, spec.min)} to ${withUnit(spec, spec.max)}`;
  if (!spec.exclusiveMin && !spec.exclusiveMax) return `from ${withUnit(spec, spec.min)} to ${withUnit(spec, spec.max)}`;
  return `${low} and ${high}`;
}

/** The problem with a field's text in the form's words (label, units, the allowed range), or its value. */
export function parseTuneField(spec: TuneFieldSpec, text: string): { value: number } | { error: string } {
  const trimmed = text.trim();
  const value = Number(trimmed);
  if (trimmed === "" || !Number.isFinite(value)) return { error: `${spec.label}: enter a number, ${fieldRange(spec)}` };
  if (spec.integer && !Number.isInteger(value)) return { error: `${spec.label} must be ${fieldRange(spec)}, not ${value}` };
  const belowMin = spec.exclusiveMin ? value <= spec.min : value < spec.min;
  const aboveMax = spec.exclusiveMax ? value >= spec.max : value > spec.max;
  if (belowMin || aboveMax) return { error: `${spec.label} must be ${fieldRange(spec)}, not ${withUnit(spec, value)}` };
  return { value };
}

/**
 * A server's refusal of a tuner field (`msg` from a 422, e.g. "Input should be greater than 0") in the form's
 * words: a bound the server names becomes the field's range; anything else keeps the server's text after the label.
 */
export function tuneIssueText(spec: TuneFieldSpec, msg: string): string {
  if (/greater than|less than|should be .*(integer|number)/i.test(msg)) return `${spec.label} must be ${fieldRange(spec)}`;
  return `${spec.label}: ${msg}`;
}

/** A finished (or cancelled) job's state in one line for the status next to the button. */
export function tuneSummary(status: TuneStatus, seconds: string): string {
  const designs = `${status.trajectory.length} designs`;
  const how: Record<NonNullable<TuneStatus["stop_reason"]>, string | null> = {
    converged: "converged", iteration_limit: "iteration limit reached", cancelled: null,
    time_limit: "time limit reached",
  };
  const outcome: Record<NonNullable<TuneStatus["outcome"]>, string> = {
    improved: "a better design found", feasible_found: "a feasible design found (the baseline is not)",
    baseline_kept: "the baseline is kept", none_feasible: "no design meets the PM floor",
  };
  const parts = [status.stop_reason ? how[status.stop_reason] : null, status.outcome ? outcome[status.outcome] : null];
  const verb = status.status === "cancelled" ? "cancelled after" : "done in";
  return `${verb} ${seconds} s: ${designs}` + (parts.some(Boolean) ? `; ${parts.filter(Boolean).join(", ")}` : "");
}

export interface ScatterData {
  /** ω_r in the display unit, ascending. */
  x: number[];
  feasible: (number | null)[];
  infeasible: (number | null)[];
  best: (number | null)[];
  baseline: (number | null)[];
  /** The trajectory point behind each x (for the hover read-out). */
  points: TunePoint[];
}

const samePoint = (a: TunePoint | null, b: TunePoint) =>
  a !== null && a.w_r_rad_s === b.w_r_rad_s && a.gamma === b.gamma;

/** The tried designs as uPlot data on an ascending x (ω_r), one series per kind, γ where a point is. */
export function scatterData(
  trajectory: TunePoint[], best: TunePoint | null, baseline: TunePoint | null, units: FrequencyUnit,
): ScatterData {
  const points = trajectory.filter((p) => Number.isFinite(p.w_r_rad_s) && p.w_r_rad_s > 0 && Number.isFinite(p.gamma));
  for (const extra of [best, baseline]) {
    if (extra && extra.w_r_rad_s > 0 && !points.some((p) => samePoint(extra, p))) points.push(extra);
  }
  points.sort((a, b) => a.w_r_rad_s - b.w_r_rad_s);
  return {
    x: points.map((p) => radSToDisplay(p.w_r_rad_s, units)),
    feasible: points.map((p) => (p.feasible ? p.gamma : null)),
    infeasible: points.map((p) => (p.feasible ? null : p.gamma)),
    best: points.map((p) => (samePoint(best, p) ? p.gamma : null)),
    baseline: points.map((p) => (samePoint(baseline, p) ? p.gamma : null)),
    points,
  };
}

/** The parameters the tuner may change; a result fits a design that differs only in these. */
export const TUNED_PARAMS = ["w_r_rad_s", "gamma"] as const;

export function sameParamsExceptTuned(a: Record<string, ParamValue>, b: Record<string, ParamValue>): boolean {
  const names = new Set([...Object.keys(a), ...Object.keys(b)]);
  return [...names].every((name) => (TUNED_PARAMS as readonly string[]).includes(name) || a[name] === b[name]);
}

/** The values "apply best" writes: six significant digits (like the sliders), inside the parameters' bounds. */
export function tunedValues(
  best: TunePoint, bounds: Record<string, { min: number | null; max: number | null }>,
): Record<(typeof TUNED_PARAMS)[number], number> {
  const clamp = (name: string, value: number) => {
    const spec = bounds[name];
    let v = Number(value.toPrecision(6));
    if (spec?.min !== null && spec?.min !== undefined) v = Math.max(v, spec.min);
    if (spec?.max !== null && spec?.max !== undefined) v = Math.min(v, spec.max);
    return v;
  };
  return { w_r_rad_s: clamp("w_r_rad_s", best.w_r_rad_s), gamma: clamp("gamma", best.gamma) };
}
