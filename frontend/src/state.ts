// The design: everything the URL hash, a saved design file and the UI describe. Parameter values are in the
// API's units (rad/s for angular frequencies) whatever the display unit is.

import { DEFAULT_TRIGGER, copyTrigger, sanitizeTrigger, type TriggerState } from "./trigger";
import type { ParamSpec, PlantRequest, PresetsResponse, ScenarioTarget } from "./types";

export type FrequencyUnit = "hz" | "rad_s";
export type ParamValue = number | boolean;

export const HARMONIC_ORDERS = [3, 5, 7, 9] as const;
export type HarmonicOrder = (typeof HARMONIC_ORDERS)[number];

export type PlantState =
  | { kind: "stage" }
  | { kind: "tf"; num: number[]; den: number[]; delayS: number }
  | { kind: "frd"; name: string; freqHz: number[]; re: number[]; im: number[] };

export interface ScenarioState {
  /** Where the vibration enters: a reference to track (µm) or a disturbance at the plant input (V). */
  target: ScenarioTarget;
  sineFreqHz: number;
  sineAmplitude: number;
  sineDurationS: number;
  noiseRms: number;
  noiseBandHz: [number, number];
  noiseDurationS: number;
  stepDurationS: number;
  /** Encoder quantisation of the measured position (on/off), and its resolution in µm. */
  quantization: boolean;
  quantizationUm: number;
  /** Measurement noise added to the measured position (on/off), and its RMS in µm (white at the sample rate). */
  measurementNoise: boolean;
  measurementNoiseUm: number;
  /** The sine plot's y-range: the steady state (the last periods) or the whole run (start-up included). */
  sineYRange: SineYRange;
}

export type SineYRange = "steady" | "full";

export interface DesignState {
  params: Record<string, ParamValue>;
  visible: Record<string, boolean>;
  units: FrequencyUnit;
  harmonicN: HarmonicOrder;
  scenario: ScenarioState;
  plant: PlantState;
  /** The shaped reset of the reset controllers (trigger.ts). */
  trigger: TriggerState;
}

/** What the store needs to know about the API: parameter specs and controller ids (from GET /api/presets). */
export interface DesignSpec {
  params: Record<string, ParamSpec>;
  controllerIds: string[];
}

export function specFromPresets(presets: PresetsResponse): DesignSpec {
  return { params: presets.params, controllerIds: presets.controllers.map((c) => c.id) };
}

/** The paper's setup: a Mercury M2000 linear encoder with 100 nm resolution (also the unit of its Table 1). */
export const PAPER_ENCODER_UM = 0.1;

export const DEFAULT_SCENARIO: Readonly<ScenarioState> = {
  target: "reference",
  sineFreqHz: 10,
  sineAmplitude: 1,
  sineDurationS: 2,
  noiseRms: 1,
  noiseBandHz: [0.5, 30],
  noiseDurationS: 10,
  stepDurationS: 0.1,
  quantization: true, // the paper's setup: its encoder (PAPER_ENCODER_UM)
  quantizationUm: PAPER_ENCODER_UM,
  measurementNoise: false,
  measurementNoiseUm: 0.01,
  sineYRange: "steady",
};

export function defaultDesign(spec: DesignSpec): DesignState {
  const params: Record<string, ParamValue> = {};
  for (const [name, paramSpec] of Object.entries(spec.params)) params[name] = paramSpec.value;
  const visible: Record<string, boolean> = {};
  for (const id of spec.controllerIds) visible[id] = true;
  return {
    params,
    visible,
    units: "hz",
    harmonicN: 3,
    scenario: { ...DEFAULT_SCENARIO, noiseBandHz: [...DEFAULT_SCENARIO.noiseBandHz] },
    plant: { kind: "stage" },
    trigger: copyTrigger(DEFAULT_TRIGGER),
  };
}

export function isAngularFrequency(paramSpec: ParamSpec): boolean {
  return paramSpec.unit === "rad/s";
}

/** Whether a parameter is edited on a log scale (positive range spanning more than a decade). */
export function isLogScale(paramSpec: ParamSpec): boolean {
  return (
    typeof paramSpec.value === "number" &&
    paramSpec.min !== null &&
    paramSpec.max !== null &&
    paramSpec.min > 0 &&
    paramSpec.max / paramSpec.min > 10
  );
}

/** Reason why `value` is not acceptable for the parameter, or null when it is. */
export function paramProblem(name: string, paramSpec: ParamSpec, value: unknown): string | null {
  if (typeof paramSpec.value === "boolean") {
    return typeof value === "boolean" ? null : `${name} must be true or false`;
  }
  if (typeof value !== "number" || !Number.isFinite(value)) return `${name} must be a number`;
  if (paramSpec.min !== null && value < paramSpec.min) {
    return `${name} must be ≥ ${paramSpec.min}${paramSpec.unit ? " " + paramSpec.unit : ""}`;
  }
  if (paramSpec.max !== null && value > paramSpec.max) {
    return `${name} must be ≤ ${paramSpec.max}${paramSpec.unit ? " " + paramSpec.unit : ""}`;
  }
  return null;
}

export function plantRequest(plant: PlantState): PlantRequest {
  switch (plant.kind) {
    case "stage":
      return { kind: "stage" };
    case "tf":
      return { kind: "tf", num: plant.num, den: plant.den, delay_s: plant.delayS };
    case "frd":
      return { kind: "frd", freq_hz: plant.freqHz, re: plant.re, im: plant.im };
  }
}

/** Time-domain simulation needs a model; a measured FRF only has frequency-domain data. */
export function plantSupportsTimeDomain(plant: PlantState): boolean {
  return plant.kind !== "frd";
}

/** Why a measured FRF plant cannot be simulated, and what to use instead (messages of the time-domain tools). */
export const FRF_NO_TIME_MODEL = "a measured FRF has no time-domain model";
export const USE_A_MODEL = "use the stage model or a transfer function";

const isFiniteNumber = (value: unknown): value is number => typeof value === "number" && Number.isFinite(value);
const isPositive = (value: unknown): value is number => isFiniteNumber(value) && value > 0;
const isNumberArray = (value: unknown): value is number[] =>
  Array.isArray(value) && value.every(isFiniteNumber);

function sanitizePlant(candidate: unknown, problems: string[]): PlantState | undefined {
  if (candidate === undefined) return undefined;
  const plant = candidate as Record<string, unknown> | null;
  if (plant?.kind === "stage") return { kind: "stage" };
  if (plant?.kind === "tf") {
    const delayS = plant.delayS ?? 0;
    if (isNumberArray(plant.num) && isNumberArray(plant.den) && plant.num.length > 0 && plant.den.length > 0 &&
        isFiniteNumber(delayS) && delayS >= 0) {
      return { kind: "tf", num: [...plant.num], den: [...plant.den], delayS };
    }
    problems.push("plant: transfer function needs numeric num, den and delay_s ≥ 0");
    return undefined;
  }
  if (plant?.kind === "frd") {
    const { freqHz, re, im } = plant;
    if (isNumberArray(freqHz) && isNumberArray(re) && isNumberArray(im) && freqHz.length >= 2 &&
        re.length === freqHz.length && im.length === freqHz.length && freqHz.every((f) => f > 0)) {
      const name = typeof plant.name === "string" ? plant.name : "measured FRF";
      return { kind: "frd", name, freqHz: [...freqHz], re: [...re], im: [...im] };
    }
    problems.push("plant: FRF needs equal-length positive freqHz, re, im (≥ 2 points)");
    return undefined;
  }
  problems.push(`plant: unknown kind ${JSON.stringify(plant?.kind)}`);
  return undefined;
}

function sanitizeScenario(candidate: unknown, base: ScenarioState, problems: string[]): ScenarioState {
  const scenario = { ...base, noiseBandHz: [...base.noiseBandHz] as [number, number] };
  if (candidate === undefined || candidate === null || typeof candidate !== "object") return scenario;
  const given = candidate as Record<string, unknown>;
  if (given.target !== undefined) {
    if (given.target === "reference" || given.target === "disturbance") scenario.target = given.target;
    else problems.push(`scenario.target must be reference or disturbance`);
  }
  const positiveKeys = ["sineFreqHz", "sineAmplitude", "sineDurationS", "noiseRms", "noiseDurationS",
    "stepDurationS", "quantizationUm", "measurementNoiseUm"] as const;
  for (const key of positiveKeys) {
    if (given[key] === undefined) continue;
    if (isPositive(given[key])) scenario[key] = given[key];
    else problems.push(`scenario.${key} must be a positive number`);
  }
  for (const key of ["quantization", "measurementNoise"] as const) {
    if (given[key] === undefined) continue;
    if (typeof given[key] === "boolean") scenario[key] = given[key];
    else problems.push(`scenario.${key} must be true or false`);
  }
  if (given.sineYRange !== undefined) {
    if (given.sineYRange === "steady" || given.sineYRange === "full") scenario.sineYRange = given.sineYRange;
    else problems.push("scenario.sineYRange must be steady or full");
  }
  if (given.noiseBandHz !== undefined) {
    const band = given.noiseBandHz;
    if (Array.isArray(band) && band.length === 2 && isPositive(band[0]) && isPositive(band[1]) && band[0] < band[1]) {
      scenario.noiseBandHz = [band[0], band[1]];
    } else {
      problems.push("scenario.noiseBandHz must be [low, high] with 0 < low < high");
    }
  }
  return scenario;
}

/**
 * Merge a partial, untrusted design (from a URL hash or a JSON file) onto `base`. Unknown keys are ignored;
 * each invalid value keeps the base value and adds a human-readable problem.
 */
export function sanitizeDesign(
  candidate: unknown,
  base: DesignState,
  spec: DesignSpec,
): { design: DesignState; problems: string[] } {
  const problems: string[] = [];
  const design: DesignState = {
    params: { ...base.params },
    visible: { ...base.visible },
    units: base.units,
    harmonicN: base.harmonicN,
    scenario: sanitizeScenario(undefined, base.scenario, problems),
    plant: base.plant,
    trigger: copyTrigger(base.trigger),
  };
  if (candidate === null || typeof candidate !== "object" || Array.isArray(candidate)) {
    if (candidate !== undefined) problems.push("design is not an object");
    return { design, problems };
  }
  const given = candidate as Record<string, unknown>;
  if (given.params && typeof given.params === "object") {
    for (const [name, value] of Object.entries(given.params as Record<string, unknown>)) {
      const paramSpec = spec.params[name];
      if (!paramSpec) {
        problems.push(`unknown parameter ${name}`);
        continue;
      }
      const problem = paramProblem(name, paramSpec, value);
      if (problem) problems.push(problem);
      else design.params[name] = value as ParamValue;
    }
  }
  if (given.visible && typeof given.visible === "object") {
    for (const [id, shown] of Object.entries(given.visible as Record<string, unknown>)) {
      if (spec.controllerIds.includes(id) && typeof shown === "boolean") design.visible[id] = shown;
    }
  }
  if (given.units !== undefined) {
    if (given.units === "hz" || given.units === "rad_s") design.units = given.units;
    else problems.push("units must be hz or rad_s");
  }
  if (given.harmonicN !== undefined) {
    if ((HARMONIC_ORDERS as readonly unknown[]).includes(given.harmonicN)) {
      design.harmonicN = given.harmonicN as HarmonicOrder;
    } else {
      problems.push("harmonicN must be 3, 5, 7 or 9");
    }
  }
  design.scenario = sanitizeScenario(given.scenario, base.scenario, problems);
  const plant = sanitizePlant(given.plant, problems);
  if (plant) design.plant = plant;
  design.trigger = sanitizeTrigger(given.trigger, base.trigger, spec.controllerIds, problems);
  return { design, problems };
}

export const DESIGN_FILE_FORMAT = "resetlab-design";
export const DESIGN_FILE_VERSION = 1;

export function designToFile(design: DesignState): string {
  return JSON.stringify({ format: DESIGN_FILE_FORMAT, version: DESIGN_FILE_VERSION, ...design }, null, 2);
}

export function designFromFile(
  text: string,
  base: DesignState,
  spec: DesignSpec,
): { design: DesignState; problems: string[] } {
  let parsed: unknown;
  try {
    parsed = JSON.parse(text);
  } catch (error) {
    return { design: base, problems: [`not JSON: ${(error as Error).message}`] };
  }
  const format = (parsed as { format?: unknown } | null)?.format;
  if (format !== undefined && format !== DESIGN_FILE_FORMAT) {
    return { design: base, problems: [`not a ResetLab design (format ${JSON.stringify(format)})`] };
  }
  return sanitizeDesign(parsed, base, spec);
}
