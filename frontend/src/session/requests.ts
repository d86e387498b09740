// Request bodies built from the design: what each route is asked for the design on screen. No DOM.

import { FRF_NO_TIME_MODEL, plantRequest, plantSupportsTimeDomain, USE_A_MODEL, type DesignState } from "../state";
import type {
  AnalyzeField, AnalyzeRequest, AnalyzeResponse, AnsweredField, ClosedLoopCheckRequest, ControllerRequest,
  DesignCglpRequest, DesignSolveFor, DesignTriggerRequest, ExportRequest, ScenarioRequest, ScenarioTarget,
  SimulateRequest, SimulationSignal, StabilityRequest, SweepRequest, TableRequest, TuneRequest, VizRequest,
} from "../types";
import type { TuneField } from "../tune";
import { CHECK_HARMONICS, isResetResult } from "../closedloop";
import { DEFAULT_TRIGGER, encodeTrigger, resetControllers, triggerFor, type TriggerKind } from "../trigger";

/** Frequency grid of every analysis: wide enough for ω_b = 0.01 Hz and the plant's delay (< 90° of delay phase per point). */
export const FREQUENCY_GRID = { f_min_hz: 1e-3, f_max_hz: 1e4, points: 320 };
export const SAMPLE_RATE_HZ = 10_000;
export const MAX_TIME_POINTS = 2000;
/** While dragging, fewer points (min/max decimated, so peaks stay): a quarter of the JSON to encode and parse. */
export const LIVE_MAX_TIME_POINTS = 500;
/** Short horizons while dragging, so time plots keep up; the full ones come on release. */
export const LIVE_DURATION_S = { step: 0.05, sine: 0.5 };
/** Padé order of the plant delay in the stability test. */
export const STABILITY_PADE_ORDER = 3;

export const TIME_CHANNELS = ["step", "sine", "noise"] as const;
export type TimeChannelName = (typeof TIME_CHANNELS)[number];
/** Each time plot asks only for the signal it draws. */
export const PLOT_SIGNALS: Record<TimeChannelName, SimulationSignal[]> = {
  step: ["y"], sine: ["e"], noise: ["cumulative_psd"],
};

/** What the closed-loop check and the stability test depend on besides their own inputs: plant and parameters. */
export function designKey(design: DesignState): string {
  const trigger = triggerKey(design);
  return JSON.stringify(trigger ? [plantRequest(design.plant), design.params, trigger] : [plantRequest(design.plant), design.params]);
}

/** The reset trigger as the hash writes it ("" without one): part of the design's key when set. */
function triggerKey(design: DesignState): string {
  const query = new URLSearchParams();
  encodeTrigger(design.trigger ?? DEFAULT_TRIGGER, query);
  return query.toString();
}

/** The plant as sent, as JSON: tells whether an answer was made for the plant the design has now. */
export function plantKey(design: DesignState): string {
  return JSON.stringify(plantRequest(design.plant));
}

/** Every controller `ids` with the design's parameters. */
export function controllerRequests(ids: readonly string[], design: DesignState): ControllerRequest[] {
  return ids.map((preset) => withTrigger({ preset, params: { ...design.params } }, design));
}

/** The controller with the design's reset trigger, if it has one (reset controllers not opted out). */
function withTrigger(controller: ControllerRequest, design: DesignState): ControllerRequest {
  const trigger = design.trigger ? triggerFor(design.trigger, controller.preset, resetControllers()) : null;
  return trigger ? { ...controller, reset_trigger: trigger } : controller;
}

/** The top-level time regularisation of simulations, checks and exports (absent when 0, the default). */
export function resetIntervalRequest(design: DesignState): { min_reset_interval_s?: number } {
  const interval = design.trigger?.minResetIntervalS ?? 0;
  return interval > 0 ? { min_reset_interval_s: interval } : {};
}

/** What the app draws of an analysis (`include`): the sensitivity is drawn from the loop, so neither it nor the
 * count of undefined points is asked for; margins and the closed loops follow the request's flags. */
export const ANALYSIS_FIELDS: readonly AnalyzeField[] = ["gain_scale", "df", "hosidf", "loop", "harmonic_loops",
  "loop_phase_deg", "margins", "closed_loop", "closed_loop_disturbance"] satisfies
  readonly (AnsweredField | "margins" | "closed_loop" | "closed_loop_disturbance")[];

export function analyzeRequest(ids: readonly string[], design: DesignState): AnalyzeRequest {
  return {
    plant: plantRequest(design.plant),
    controllers: controllerRequests(ids, design),
    grid: FREQUENCY_GRID,
    harmonics: design.harmonicN, // highest odd order: the response holds 3 … n
    include: [...ANALYSIS_FIELDS],
  };
}

/** The scenario of time plot `name`: short horizons while `live`; the noise spectrum always has its full record. */
export function scenarioRequest(name: TimeChannelName, design: DesignState, live: boolean): ScenarioRequest {
  const scenario = design.scenario;
  const horizon = (full: number, short: number) => (live ? Math.min(full, short) : full);
  if (name === "step") {
    return { kind: "step", target: "reference", amplitude: 1,
      duration_s: horizon(scenario.stepDurationS, LIVE_DURATION_S.step) };
  }
  if (name === "sine") {
    return { kind: "sine", target: scenario.target, freq_hz: scenario.sineFreqHz, amplitude: scenario.sineAmplitude,
      duration_s: horizon(scenario.sineDurationS, LIVE_DURATION_S.sine) };
  }
  return { kind: "noise", target: scenario.target, rms: scenario.noiseRms, band_hz: scenario.noiseBandHz,
    duration_s: scenario.noiseDurationS, seed: 0 };
}

/** The point budget of a time plot's simulation. */
export const maxTimePoints = (live: boolean): number => (live ? LIVE_MAX_TIME_POINTS : MAX_TIME_POINTS);

/** The measurement chain of the time plots: encoder quantisation and measurement noise, each off (0) or on. */
export interface MeasurementRequest {
  quantization_um: number;
  noise_rms_um: number;
  noise_seed: number;
  /** The controllers' minimum time between resets (absent: 0); part of the time plots' cache keys with the rest. */
  min_reset_interval_s?: number;
}

/** The seed of the measurement noise: the same noise on every redraw, so that a change of the design shows. */
export const MEASUREMENT_NOISE_SEED = 1;

export function measurementRequest(design: DesignState): MeasurementRequest {
  const scenario = design.scenario;
  return {
    quantization_um: scenario.quantization ? scenario.quantizationUm : 0,
    noise_rms_um: scenario.measurementNoise ? scenario.measurementNoiseUm : 0,
    noise_seed: MEASUREMENT_NOISE_SEED,
    ...resetIntervalRequest(design),
  };
}

export function simulateRequest(analyzed: AnalyzeRequest, controllers: ControllerRequest[], name: TimeChannelName,
  scenario: ScenarioRequest, live: boolean, measurement: MeasurementRequest = NO_MEASUREMENT_EFFECTS):
  SimulateRequest {
  return {
    plant: analyzed.plant,
    controllers,
    scenario,
    fs_hz: SAMPLE_RATE_HZ,
    ...measurement,
    max_points: maxTimePoints(live),
    signals: PLOT_SIGNALS[name],
  };
}

/** An ideal measurement: no quantisation, no noise. */
export const NO_MEASUREMENT_EFFECTS: Readonly<MeasurementRequest> = { quantization_um: 0, noise_rms_um: 0, noise_seed: 0 };

export function stabilityRequest(ids: readonly string[], design: DesignState): StabilityRequest {
  return { plant: plantRequest(design.plant), controllers: controllerRequests(ids, design),
    pade_order: STABILITY_PADE_ORDER };
}

export function closedLoopCheckRequest(design: DesignState, controllers: ControllerRequest[], freqHz: number[],
  target: ScenarioTarget): ClosedLoopCheckRequest {
  return { plant: plantRequest(design.plant), controllers, freq_hz: freqHz, harmonics: CHECK_HARMONICS, target,
    ...resetIntervalRequest(design) };
}

/** The trust check of the visible reset controllers at `freqHz`; throws the reason it cannot run. */
export function trustCheckRequest(ids: readonly string[], design: DesignState, analysis: AnalyzeResponse | null,
  freqHz: number[], target: ScenarioTarget): ClosedLoopCheckRequest {
  if (!plantSupportsTimeDomain(design.plant)) {
    throw new Error(`the check simulates the loop: ${FRF_NO_TIME_MODEL} (${USE_A_MODEL})`);
  }
  if (!analysis) throw new Error("no analysis yet: wait for the plots");
  const resetIds = new Set(analysis.results.filter(isResetResult).map((result) => result.id));
  const controllers = controllerRequests(ids, design)
    .filter((controller) => resetIds.has(controller.preset) && design.visible[controller.preset]);
  if (controllers.length === 0) throw new Error("no visible reset controller to check: show one in Controllers");
  return closedLoopCheckRequest(design, controllers, freqHz, target);
}

export function designCglpRequest(design: DesignState, targetLeadDeg: number, solveFor: DesignSolveFor):
  DesignCglpRequest {
  return { plant: plantRequest(design.plant), params: { ...design.params }, target_lead_deg: targetLeadDeg,
    solve_for: solveFor };
}

export function tableRequest(design: DesignState): TableRequest {
  return { plant: plantRequest(design.plant), params: design.params };
}

export function tuneRequest(design: DesignState, form: Record<TuneField, number>): TuneRequest {
  return { plant: plantRequest(design.plant), params: { ...design.params }, pm_floor_deg: form.pm_floor_deg,
    rms: form.rms, band_hz: [...design.scenario.noiseBandHz] as [number, number], duration_s: form.duration_s,
    seed: form.seed, maxiter: form.maxiter, popsize: form.popsize };
}

export function exportRequest(design: DesignState, id: string, fsHz: number, name: string): ExportRequest {
  return { plant: plantRequest(design.plant), controller: withTrigger({ preset: id, params: { ...design.params } }, design),
    fs_hz: fsHz, name, ...resetIntervalRequest(design) };
}

/** What the 3D view animates: two presets with the design's parameters on its plant, on one of its scenarios. */
export function vizRequest(design: DesignState, controllers: [string, string], scenario: string): VizRequest {
  return { controllers, scenario, plant: plantRequest(design.plant), params: { ...design.params } };
}

/** The reset-trigger design helper for controller `id` over `bandHz` (its own trigger is replaced by the proposal). */
export function designTriggerRequest(design: DesignState, id: string, bandHz: [number, number],
  kind: TriggerKind | "auto"): DesignTriggerRequest {
  return { plant: plantRequest(design.plant), controller: { preset: id, params: { ...design.params } },
    band_hz: bandHz, kind: kind === "none" ? "auto" : kind, harmonics: CHECK_HARMONICS,
    ...resetIntervalRequest(design) };
}

/** A design map of preset ``id`` with the design's other parameters over ``grid`` (axis name → its range); the
 * simulated metrics use the sine of the scenario (its target, frequency and amplitude) for ``durationS``. */
export function sweepRequest(design: DesignState, id: string, grid: SweepRequest["grid"],
  metrics: SweepRequest["metrics"], durationS: number): SweepRequest {
  const s = design.scenario;
  const simulated = metrics.some((m) => m === "rms" || m === "max");
  return {
    controller: withTrigger({ preset: id, params: { ...design.params } }, design),
    plant: plantRequest(design.plant),
    grid,
    metrics,
    scenario: simulated ? { kind: "sine", target: s.target, freq_hz: s.sineFreqHz, amplitude: s.sineAmplitude,
      duration_s: durationS } : null,
    cl_freq_hz: Math.min(2000, Math.max(0.1, s.sineFreqHz)),
    cl_target: s.target,
  };
}
