// Error messages in the UI's words: the control's label (ω_r, "sine frequency"), the display unit (Hz or rad/s)
// and bounds formatted as the UI shows values ("ω_r must be ≤ 159.2 kHz"). The client's own checks and the API's
// refusals (422 `detail[]`: `loc`, `msg`, `type` and pydantic's `ctx` bounds) use the same wording. No DOM.

import { formatNumber } from "./numeric";
import { isAngularFrequency, type FrequencyUnit } from "./state";
import type { ParamSpec, ValidationIssue } from "./types";

/** A control as the user sees it: its label and how its values are written (in its unit). */
export interface FieldWords {
  label: string;
  /** A value in the API's unit, as the UI writes it, with its unit ("159.2 kHz", "0.1 µm", "90°"). */
  format(value: number): string;
}

const SI_PREFIXES: [number, string][] = [[1e9, "G"], [1e6, "M"], [1e3, "k"], [1, ""], [1e-3, "m"], [1e-6, "µ"]];

/** `value` with an SI prefix on `unit` (1.592e5 Hz → "159.2 kHz"; none from 0.01 to 1000), 4 significant digits. */
export function withPrefix(value: number, unit: string): string {
  const magnitude = Math.abs(value);
  if (value === 0 || !Number.isFinite(value) || (magnitude >= 0.01 && magnitude < 1000 * (1 - 5e-5))) {
    return `${formatNumber(value, 4)} ${unit}`;
  }
  const [scale, prefix] = SI_PREFIXES.find(([s]) => magnitude >= s * (1 - 5e-5)) ?? SI_PREFIXES[SI_PREFIXES.length - 1];
  return `${formatNumber(value / scale, 4)} ${prefix}${unit}`;
}

/** An angular frequency (rad/s) in the display unit: Hz with a prefix, or rad/s. */
export function formatFrequency(wRadS: number, units: FrequencyUnit): string {
  return units === "hz" ? withPrefix(wRadS / (2 * Math.PI), "Hz") : `${formatNumber(wRadS, 4)} rad/s`;
}

/** A plain number with its unit ("3.49", "90°", "2 s"). */
export function formatPlain(value: number, unit: string): string {
  const text = formatNumber(value, 4);
  if (!unit) return text;
  return unit === "°" ? `${text}°` : `${text} ${unit}`;
}

/** The short label of a parameter: its spec's label up to the first comma ("ω_r, CgLp corner" → "ω_r"). */
export function paramLabel(name: string, spec: ParamSpec | undefined): string {
  const label = spec?.label?.split(",")[0]?.trim();
  return label || name;
}

/** How the UI names and writes parameter `name` in `units`. */
export function paramWords(name: string, spec: ParamSpec | undefined, units: FrequencyUnit): FieldWords {
  const angular = spec !== undefined && isAngularFrequency(spec);
  return {
    label: paramLabel(name, spec),
    format: (value) => (angular ? formatFrequency(value, units) : formatPlain(value, spec?.unit ?? "")),
  };
}

/** Why `value` is not acceptable for a numeric parameter, in the UI's words; null when it is. */
export function paramValueProblem(name: string, spec: ParamSpec, value: number, units: FrequencyUnit): string | null {
  const words = paramWords(name, spec, units);
  if (!Number.isFinite(value)) return `${words.label}: enter a number`;
  if (spec.min !== null && value < spec.min) return `${words.label} must be ≥ ${words.format(spec.min)}`;
  if (spec.max !== null && value > spec.max) return `${words.label} must be ≤ ${words.format(spec.max)}`;
  return null;
}

const RELATIONS: Record<string, [string, string]> = {
  greater_than: ["gt", ">"],
  greater_than_equal: ["ge", "≥"],
  less_than: ["lt", "<"],
  less_than_equal: ["le", "≤"],
};

/**
 * An API issue about one control, in the UI's words. Bounds (pydantic's `ctx`) are written in the control's unit;
 * other messages keep the API's text with the API's field name replaced by the label.
 */
export function issueWords(issue: ValidationIssue, words: FieldWords, apiName?: string): string {
  const relation = issue.type ? RELATIONS[issue.type] : undefined;
  const bound = relation ? issue.ctx?.[relation[0]] : undefined;
  if (relation && typeof bound === "number" && Number.isFinite(bound)) {
    return `${words.label} must be ${relation[1]} ${words.format(bound)}`;
  }
  if (issue.type === "finite_number") return `${words.label} must be a finite number`;
  if (issue.type === "float_parsing" || issue.type === "float_type" || issue.type === "int_type" ||
    issue.type === "int_parsing") return `${words.label} must be a number`;
  if (issue.type === "missing") return `${words.label} is missing`;
  const text = apiName ? issue.msg.split(apiName).join(words.label) : issue.msg;
  return text.startsWith(words.label) ? text : `${words.label}: ${text}`;
}

/** Client-side check of a positive quantity, worded as the API's refusals are. */
export function positiveProblem(words: FieldWords, value: number): string | null {
  if (!Number.isFinite(value)) return `${words.label}: enter a number`;
  if (value <= 0) return `${words.label} must be > ${words.format(0)}`;
  return null;
}

/** Client-side check of a quantity ≥ 0. */
export function nonNegativeProblem(words: FieldWords, value: number): string | null {
  if (!Number.isFinite(value)) return `${words.label}: enter a number`;
  if (value < 0) return `${words.label} must be ≥ ${words.format(0)}`;
  return null;
}

/** Client-side check against bounds [low, high] (either may be absent), same wording. */
export function boundsProblem(words: FieldWords, value: number, low?: number, high?: number): string | null {
  if (!Number.isFinite(value)) return `${words.label}: enter a number`;
  if (low !== undefined && value < low) return `${words.label} must be ≥ ${words.format(low)}`;
  if (high !== undefined && value > high) return `${words.label} must be ≤ ${words.format(high)}`;
  return null;
}
