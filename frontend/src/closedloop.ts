// Closed-loop harmonics (pseudo-sensitivity S∞ vs the DF prediction), their check against simulation, and
// the CgLp design helper: the pure logic behind ui/closedloop.ts and ui/design.ts.

import { isIdenticallyZero, magnitudeDb, sensitivityDb, type Curve } from "./numeric";
import { paramProblem, type ParamValue } from "./state";
import type {
  AnalyzeResult, ClosedLoop, ClosedLoopCheckPoint, ClosedLoopCheckResponse, DesignCglpResponse, ParamSpec,
  ScenarioTarget,
} from "./types";

/** Frequencies of a check when the user has not edited the list. */
export const DEFAULT_CHECK_FREQS_HZ = [5, 20, 50, 150, 300];
/** Highest odd harmonic the check simulates and predicts with. */
export const CHECK_HARMONICS = 9;
/** The most frequencies one check may ask for (each is a simulation of every controller). */
export const MAX_CHECK_FREQS = 12;

/** Parse an editable list like "5, 20 50;150" (Hz): positive finite numbers, at most MAX_CHECK_FREQS; ascending
 * without repeats, as the route takes them. */
export function parseFrequencyList(text: string): { values: number[] } | { error: string } {
  const items = text.split(/[\s,;]+/).filter((item) => item !== "");
  if (items.length === 0) return { error: "enter at least one frequency (Hz)" };
  const values: number[] = [];
  for (const item of items) {
    const value = Number(item);
    if (!Number.isFinite(value) || value <= 0) return { error: `“${item}” is not a positive frequency (Hz)` };
    if (!values.includes(value)) values.push(value);
  }
  if (values.length > MAX_CHECK_FREQS) return { error: `at most ${MAX_CHECK_FREQS} frequencies per check` };
  return { values: values.sort((a, b) => a - b) };
}

export const formatFrequencyList = (values: readonly number[]): string => values.join(", ");

/** The closed-loop harmonics of a result for a reference or a plant-input disturbance (undefined if absent). */
export function closedLoopOf(result: AnalyzeResult, target: ScenarioTarget): ClosedLoop | undefined {
  return target === "reference" ? result.closed_loop : result.closed_loop_disturbance;
}

/** Whether a controller resets (non-zero higher harmonics); linear ones have S∞ equal to the DF curve. */
export function isResetResult(result: AnalyzeResult): boolean {
  const orders = Object.keys(result.hosidf).sort((a, b) => Number(a) - Number(b));
  return orders.length > 0 && !isIdenticallyZero(result.hosidf[orders[0]]);
}

const finiteOrNull = (values: readonly (number | null)[]): Curve =>
  values.map((value) => (value === null || !Number.isFinite(value) ? null : value));

/** S∞ in dB, with non-finite values as gaps. */
export function pseudoSensitivityCurve(closed: ClosedLoop): Curve {
  return finiteOrNull(closed.pseudo_sensitivity_db);
}

/**
 * The DF prediction of the error amplitude in dB: |E_1| (= |1/(1+L)| for a reference, |P/(1+L)| for a
 * plant-input disturbance). Without E_1 from the server, a reference falls back to |1/(1+L)| of the DF loop.
 */
export function dfErrorCurve(result: AnalyzeResult, target: ScenarioTarget): Curve | null {
  const closed = closedLoopOf(result, target);
  if (closed?.e1 && closed.e1.re.length) return magnitudeDb(closed.e1);
  return target === "reference" ? sensitivityDb(result.loop) : null;
}

/** The largest gap |S∞ − DF| in dB and where it is (index into the grid), or null without data. */
export function largestDifference(pseudo: Curve, df: Curve): { index: number; db: number } | null {
  let best: { index: number; db: number } | null = null;
  pseudo.forEach((value, i) => {
    const other = df[i];
    if (value === null || other === null || other === undefined) return;
    const db = value - other;
    if (best === null || Math.abs(db) > Math.abs(best.db)) best = { index: i, db };
  });
  return best;
}

/** A red flag for a check point, or null when the HOSIDF assumption held there. */
export function checkFlag(point: ClosedLoopCheckPoint): string | null {
  if (!point.stable) return "unstable in simulation";
  if (!point.resets_as_assumed) {
    const resets = point.resets_per_period;
    const counted = resets === null || !Number.isFinite(resets) ? "" : ` (${Number(resets.toPrecision(3))})`;
    return `≠ 2 resets/period${counted}`;
  }
  return null;
}

export interface CheckRow {
  id: string;
  name: string;
  point: ClosedLoopCheckPoint;
  flag: string | null;
}

/** The check's points as table rows, controller by controller, in ascending frequency. */
export function checkRows(response: ClosedLoopCheckResponse): CheckRow[] {
  return response.results.flatMap((result) =>
    [...result.points].sort((a, b) => a.freq_hz - b.freq_hz)
      .map((point) => ({ id: result.id, name: result.name, point, flag: checkFlag(point) })));
}

/** Largest |deviation| (dB) per controller over its stable points, for a one-line summary. */
export function worstDeviation(response: ClosedLoopCheckResponse): Map<string, number | null> {
  const out = new Map<string, number | null>();
  for (const result of response.results) {
    const deviations = result.points.flatMap((p) =>
      p.deviation_db !== null && Number.isFinite(p.deviation_db) ? [Math.abs(p.deviation_db)] : []);
    out.set(result.id, deviations.length ? Math.max(...deviations) : null);
  }
  return out;
}

type Params = Record<string, ParamValue>;

/** Whether two parameter sets agree on everything except `except` (the solved parameter). */
export function sameParamsExcept(a: Params, b: Params, except?: string): boolean {
  const names = new Set([...Object.keys(a), ...Object.keys(b)]);
  for (const name of names) {
    if (name !== except && a[name] !== b[name]) return false;
  }
  return true;
}

/** The solved value to put in the design, or the reason it cannot be applied. */
export function solvedValue(
  response: DesignCglpResponse,
  specs: Record<string, ParamSpec>,
): { name: string; value: number } | { error: string } {
  const name = response.solve_for;
  const spec = specs[name];
  if (!spec) return { error: `unknown parameter ${name}` };
  const value = typeof response.params?.[name] === "number" ? (response.params[name] as number) : response.value;
  const problem = paramProblem(name, spec, value);
  return problem ? { error: problem } : { name, value: value as number }; // no problem: a finite number
}
