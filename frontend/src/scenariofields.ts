// The scenario panel's numeric fields: what each is called and in which unit it is shown, and which part of a
// simulate request (an API error's `loc`) each becomes. No DOM.

import { formatPlain, withPrefix, type FieldWords } from "./messages";
import type { ScenarioState } from "./state";

export type ScenarioField =
  | "sineFreqHz" | "sineAmplitude" | "sineDurationS" | "noiseRms" | "bandLowHz" | "bandHighHz" | "noiseDurationS"
  | "stepDurationS" | "quantizationUm" | "measurementNoiseUm";

export interface ScenarioFieldSpec {
  key: ScenarioField;
  label: string;
  /** The unit shown: µm/V follow the scenario's target; nm fields hold µm in the design. */
  unit: (scenario: Pick<ScenarioState, "target">) => string;
  /** Shown value = design value × scale (nm entries of µm values). */
  scale: number;
}

/** µm for a reference to track, V for a disturbance at the plant input. */
export const targetUnit = (scenario: Pick<ScenarioState, "target">): string =>
  scenario.target === "reference" ? "µm" : "V";

const fixed = (unit: string) => () => unit;

export const SCENARIO_FIELDS: readonly ScenarioFieldSpec[] = [
  { key: "sineFreqHz", label: "sine frequency", unit: fixed("Hz"), scale: 1 },
  { key: "sineAmplitude", label: "sine amplitude", unit: targetUnit, scale: 1 },
  { key: "sineDurationS", label: "sine duration", unit: fixed("s"), scale: 1 },
  { key: "noiseRms", label: "noise RMS", unit: targetUnit, scale: 1 },
  { key: "bandLowHz", label: "noise band low", unit: fixed("Hz"), scale: 1 },
  { key: "bandHighHz", label: "noise band high", unit: fixed("Hz"), scale: 1 },
  { key: "noiseDurationS", label: "noise duration", unit: fixed("s"), scale: 1 },
  { key: "stepDurationS", label: "step duration", unit: fixed("s"), scale: 1 },
  { key: "quantizationUm", label: "encoder resolution", unit: fixed("nm"), scale: 1000 },
  { key: "measurementNoiseUm", label: "measurement noise RMS", unit: fixed("nm"), scale: 1000 },
];

export const scenarioFieldSpec = (key: ScenarioField): ScenarioFieldSpec =>
  SCENARIO_FIELDS.find((field) => field.key === key)!;

/** How the UI names and writes scenario field `key` (values in the design's unit, e.g. µm for nm fields). */
export function scenarioWords(key: ScenarioField, scenario: Pick<ScenarioState, "target">): FieldWords {
  const field = scenarioFieldSpec(key);
  const unit = field.unit(scenario);
  // frequencies with a prefix (500 kHz), as the parameters' messages write them
  return { label: field.label, format: (value) => (unit === "Hz" ? withPrefix(value, "Hz")
    : formatPlain(value * field.scale, unit)) };
}

/**
 * The scenario field a simulate request's `loc` names: the scenario's parts by name (the duration by the plot that
 * asked, `source`), the measurement chain at the top level. null: the scenario as a whole.
 */
export function scenarioFieldOf(loc: readonly (string | number)[], source?: string): ScenarioField | null {
  const at = loc.indexOf("scenario");
  if (at < 0) {
    if (loc.includes("quantization_um")) return "quantizationUm";
    if (loc.includes("noise_rms_um")) return "measurementNoiseUm";
    return null;
  }
  const part = loc[at + 1];
  switch (part) {
    case "freq_hz":
      return "sineFreqHz";
    case "amplitude":
      return source === "step" ? null : "sineAmplitude";
    case "rms":
      return "noiseRms";
    case "band_hz":
      return loc[at + 2] === 1 ? "bandHighHz" : "bandLowHz";
    case "duration_s":
      return source === "step" ? "stepDurationS" : source === "sine" ? "sineDurationS"
        : source === "noise" ? "noiseDurationS" : null;
    default:
      return null;
  }
}
