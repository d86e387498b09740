// The URL hash holds the whole design, readable and shareable:
//   #v=1&w_c_rad_s=942&k_p=3.49&…&normalize=1&show=pid,pi2d,…&units=hz&n=3&target=reference&sine_hz=10…
//   &quant=0&quant_um=0.1&mnoise=0&mnoise_um=0.01&sine_y=steady
//   &plant=stage | plant=tf&num=…&den=…&delay_s=… | plant=frd&frd_hz=…&frd_re=…&frd_im=…
//   &trig=lead&trig_hz=…&trig_gap_s=…&trig_off=<ids> (the reset trigger, trigger.ts; absent: none)
// Numbers are written with String(), which round-trips doubles exactly.

import { sanitizeDesign, type DesignSpec, type DesignState } from "./state";
import { decodeTrigger, encodeTrigger } from "./trigger";

export const HASH_VERSION = "1";

const numberList = (values: readonly number[]) => values.map((value) => String(value)).join(",");

function parseNumber(text: string | null): number {
  if (text === null || text.trim() === "") return Number.NaN;
  return Number(text);
}

function parseNumberList(text: string | null): number[] | undefined {
  if (text === null) return undefined;
  if (text.trim() === "") return [];
  return text.split(",").map((item) => parseNumber(item));
}

function parseBoolean(text: string): boolean | string {
  if (text === "1" || text === "true") return true;
  if (text === "0" || text === "false") return false;
  return text; // left for sanitizeDesign to reject
}

export function encodeDesign(design: DesignState): string {
  const query = new URLSearchParams();
  query.set("v", HASH_VERSION);
  for (const [name, value] of Object.entries(design.params)) {
    query.set(name, typeof value === "boolean" ? (value ? "1" : "0") : String(value));
  }
  query.set("show", Object.keys(design.visible).filter((id) => design.visible[id]).join(","));
  query.set("units", design.units);
  query.set("n", String(design.harmonicN));
  const scenario = design.scenario;
  query.set("target", scenario.target);
  query.set("sine_hz", String(scenario.sineFreqHz));
  query.set("sine_amp", String(scenario.sineAmplitude));
  query.set("sine_s", String(scenario.sineDurationS));
  query.set("noise_rms", String(scenario.noiseRms));
  query.set("noise_band_hz", numberList(scenario.noiseBandHz));
  query.set("noise_s", String(scenario.noiseDurationS));
  query.set("step_s", String(scenario.stepDurationS));
  query.set("quant", scenario.quantization ? "1" : "0");
  query.set("quant_um", String(scenario.quantizationUm));
  query.set("mnoise", scenario.measurementNoise ? "1" : "0");
  query.set("mnoise_um", String(scenario.measurementNoiseUm));
  query.set("sine_y", scenario.sineYRange);
  const plant = design.plant;
  query.set("plant", plant.kind);
  if (plant.kind === "tf") {
    query.set("num", numberList(plant.num));
    query.set("den", numberList(plant.den));
    query.set("delay_s", String(plant.delayS));
  } else if (plant.kind === "frd") {
    query.set("frd_name", plant.name);
    query.set("frd_hz", numberList(plant.freqHz));
    query.set("frd_re", numberList(plant.re));
    query.set("frd_im", numberList(plant.im));
  }
  encodeTrigger(design.trigger, query);
  // URLSearchParams escapes commas; they are safe in a fragment and keep links readable.
  return "#" + query.toString().replace(/%2C/gi, ",");
}

/**
 * Decode a URL hash onto `base` (the defaults). Missing keys keep the base value; invalid ones are
 * reported in `problems` and ignored, so a garbage hash yields the defaults.
 */
export function decodeDesign(
  hash: string,
  base: DesignState,
  spec: DesignSpec,
): { design: DesignState; problems: string[] } {
  const text = hash.startsWith("#") ? hash.slice(1) : hash;
  if (text.trim() === "") return { design: base, problems: [] };
  let query: URLSearchParams;
  try {
    query = new URLSearchParams(text);
  } catch {
    return { design: base, problems: ["unreadable URL hash"] };
  }
  const problems: string[] = [];
  const version = query.get("v");
  if (version !== null && version !== HASH_VERSION) problems.push(`unknown hash version ${version}`);

  const candidate: Record<string, unknown> = {};
  const params: Record<string, unknown> = {};
  for (const [name, paramSpec] of Object.entries(spec.params)) {
    const raw = query.get(name);
    if (raw === null) continue;
    params[name] = typeof paramSpec.value === "boolean" ? parseBoolean(raw) : parseNumber(raw);
  }
  candidate.params = params;

  const shown = query.get("show");
  if (shown !== null) {
    const ids = new Set(shown.split(",").filter((id) => id !== ""));
    candidate.visible = Object.fromEntries(spec.controllerIds.map((id) => [id, ids.has(id)]));
  }
  const units = query.get("units");
  if (units !== null) candidate.units = units;
  const order = query.get("n");
  if (order !== null) candidate.harmonicN = parseNumber(order);

  const scenario: Record<string, unknown> = {};
  const target = query.get("target");
  if (target !== null) scenario.target = target;
  const scenarioNumbers: [string, string][] = [
    ["sine_hz", "sineFreqHz"], ["sine_amp", "sineAmplitude"], ["sine_s", "sineDurationS"],
    ["noise_rms", "noiseRms"], ["noise_s", "noiseDurationS"], ["step_s", "stepDurationS"],
    ["quant_um", "quantizationUm"], ["mnoise_um", "measurementNoiseUm"],
  ];
  for (const [key, field] of scenarioNumbers) {
    const raw = query.get(key);
    if (raw !== null) scenario[field] = parseNumber(raw);
  }
  for (const [key, field] of [["quant", "quantization"], ["mnoise", "measurementNoise"]] as const) {
    const raw = query.get(key);
    if (raw !== null) scenario[field] = parseBoolean(raw);
  }
  const sineY = query.get("sine_y");
  if (sineY !== null) scenario.sineYRange = sineY;
  const band = parseNumberList(query.get("noise_band_hz"));
  if (band !== undefined) scenario.noiseBandHz = band;
  candidate.scenario = scenario;

  const plantKind = query.get("plant");
  if (plantKind === "tf") {
    candidate.plant = {
      kind: "tf",
      num: parseNumberList(query.get("num")),
      den: parseNumberList(query.get("den")),
      delayS: query.get("delay_s") === null ? 0 : parseNumber(query.get("delay_s")),
    };
  } else if (plantKind === "frd") {
    candidate.plant = {
      kind: "frd",
      name: query.get("frd_name") ?? "measured FRF",
      freqHz: parseNumberList(query.get("frd_hz")),
      re: parseNumberList(query.get("frd_re")),
      im: parseNumberList(query.get("frd_im")),
    };
  } else if (plantKind !== null) {
    candidate.plant = { kind: plantKind };
  }

  const trigger = decodeTrigger(query);
  if (trigger !== undefined) candidate.trigger = trigger;

  const result = sanitizeDesign(candidate, base, spec);
  return { design: result.design, problems: [...problems, ...result.problems] };
}
