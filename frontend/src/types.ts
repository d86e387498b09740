// Types of the ResetLab REST API (the contract in backend/resetlab/api). All angular frequencies sent to the
// API are in rad/s; frequencies of curves are in Hz (`freq_hz`).

export interface ComplexSeries {
  re: (number | null)[];
  im: (number | null)[];
}

export interface ParamSpec {
  value: number | boolean;
  unit: string;
  min: number | null;
  max: number | null;
  label: string;
}

export interface ControllerSpec {
  id: string;
  name: string;
  structure: unknown;
}

export interface PresetsResponse {
  params: Record<string, ParamSpec>;
  controllers: ControllerSpec[];
  plants: unknown[];
}

export type PlantRequest =
  | { kind: "stage" }
  | { kind: "tf"; num: number[]; den: number[]; delay_s: number }
  | { kind: "frd"; freq_hz: number[]; re: number[]; im: number[] };

export interface ControllerRequest {
  preset: string;
  params: Record<string, number | boolean>;
}

export interface FrequencyGrid {
  f_min_hz: number;
  f_max_hz: number;
  points: number;
}

export interface AnalyzeRequest {
  plant: PlantRequest;
  controllers: ControllerRequest[];
  grid: FrequencyGrid;
  harmonics: number;
  /** false: leave out closed_loop / closed_loop_disturbance (~40 % of the response), used while dragging. */
  closed_loop?: boolean;
  /** false: the server skips the margins (null in the answer), used while dragging. */
  margins?: boolean;
}

export interface Crossover {
  freq_hz: number;
  phase_margin_deg: number;
}

export interface GainMargin {
  freq_hz: number;
  gain_margin_db: number;
}

export interface Margins {
  crossovers: Crossover[];
  gain_margins: GainMargin[];
  peak_sensitivity_db: number | null;
}

export interface AnalyzeResult {
  id: string;
  name: string;
  gain_scale: number | null;
  df: ComplexSeries;
  hosidf: Record<string, ComplexSeries>;
  loop: ComplexSeries;
  harmonic_loops?: Record<string, ComplexSeries>;
  margins: Margins;
  /** HOSIDF closed-loop error harmonics for a unit sine reference (absent from servers before [5/6]). */
  closed_loop?: ClosedLoop;
  /** The same for a unit sine disturbance at the plant input. */
  closed_loop_disturbance?: ClosedLoop;
}

/**
 * Closed-loop error of a reset loop for a unit sine input at each analysis frequency: the first harmonic
 * E_1 (the DF prediction), the higher odd harmonics E_n, and the pseudo-sensitivity S∞ (peak of their sum).
 */
export interface ClosedLoop {
  e1: ComplexSeries;
  harmonics: Record<string, ComplexSeries>;
  /** S∞ in dB on the grid of `freq_hz`; null where undefined. */
  pseudo_sensitivity_db: (number | null)[];
  assumption: string;
}

export interface AnalyzeResponse {
  freq_hz: number[];
  results: AnalyzeResult[];
}

export type ScenarioKind = "step" | "sine" | "noise";
export type ScenarioTarget = "reference" | "disturbance";

export interface ScenarioRequest {
  kind: ScenarioKind;
  target: ScenarioTarget;
  freq_hz?: number;
  amplitude?: number;
  rms?: number;
  band_hz?: [number, number];
  duration_s: number;
  seed?: number;
}

export interface SimulateRequest {
  plant: PlantRequest;
  controllers: ControllerRequest[];
  scenario: ScenarioRequest;
  fs_hz: number;
  settle_s?: number;
  quantization_um: number;
  max_points: number;
  /** What each result carries besides its metrics (default all four). */
  signals?: SimulationSignal[];
}

export type SimulationSignal = "e" | "y" | "u" | "cumulative_psd";

export interface SimulationMetrics {
  rms: number | null;
  max: number | null;
  overshoot_pct: number | null;
  rise_time_s: number | null;
  settling_time_s: number | null;
  resets: number | null;
}

export interface SimulationResult {
  id: string;
  name: string;
  stable: boolean;
  metrics: SimulationMetrics;
  t_s: number[];
  /** Present when asked for in `signals` (all by default). */
  e?: (number | null)[];
  y?: (number | null)[];
  u?: (number | null)[];
  cumulative_psd?: { freq_hz: number[]; value: (number | null)[] };
}

export interface SimulateResponse {
  results: SimulationResult[];
}

export interface TableRequest {
  plant?: PlantRequest;
  params?: Record<string, number | boolean>;
  duration_s?: number;
}

export interface TableCell {
  preset: string;
  target: ScenarioTarget;
  freq_hz: number;
  predicted_rms: number | null;
  measured_rms: number | null;
  predicted_rms_ratio: number | null;
  measured_rms_ratio: number | null;
  predicted_max: number | null;
  measured_max: number | null;
  stable?: boolean;
}

export interface TableResponse {
  cells: TableCell[];
}

export interface ClosedLoopCheckRequest {
  plant: PlantRequest;
  controllers: ControllerRequest[];
  freq_hz: number[];
  harmonics: number;
  target: ScenarioTarget;
}

export interface ClosedLoopCheckPoint {
  freq_hz: number;
  predicted_peak_db: number | null;
  simulated_peak_db: number | null;
  deviation_db: number | null;
  resets_per_period: number | null;
  resets_as_assumed: boolean;
  stable: boolean;
}

export interface ClosedLoopCheckResponse {
  assumption: string;
  results: { id: string; name: string; points: ClosedLoopCheckPoint[] }[];
}

export type DesignSolveFor = "w_r_rad_s" | "gamma";

export interface DesignCglpRequest {
  plant: PlantRequest;
  params: Record<string, number | boolean>;
  target_lead_deg: number;
  solve_for: DesignSolveFor;
}

export interface DesignCglpResponse {
  solve_for: DesignSolveFor;
  value: number;
  lead_deg: number | null;
  phase_margin_deg: number | null;
  params: Record<string, number | boolean>;
}

/** One entry of a FastAPI 422 body: {"detail": [{"loc": [...], "msg": "...", "type": "..."}]}. */
export interface ValidationIssue {
  loc: (string | number)[];
  msg: string;
  type?: string;
}

export interface StabilityRequest {
  plant: PlantRequest;
  controllers: ControllerRequest[];
  pade_order: number;
}

export type StabilityVerdict = "certified" | "not certified";

export interface StabilityResult {
  id: string;
  name: string;
  test: string;
  verdict: StabilityVerdict;
  base_linear_stable: boolean;
  assumptions: string[];
  detail: string;
  beta: number[] | null;
}

export interface StabilityResponse {
  results: StabilityResult[];
}

export interface TuneRequest {
  plant: PlantRequest;
  params: Record<string, number | boolean>;
  pm_floor_deg: number;
  rms: number;
  band_hz: [number, number];
  duration_s: number;
  seed: number;
  maxiter: number;
  popsize: number;
}

export interface TuneStarted {
  job_id: string;
  poll: string;
}

export interface TunePoint {
  w_r_rad_s: number;
  gamma: number;
  rms: number | null;
  phase_margin_deg: number | null;
  feasible: boolean;
}

export interface TuneStatus {
  status: "running" | "done" | "error";
  progress: number;
  trajectory: TunePoint[];
  best: TunePoint | null;
  baseline: TunePoint | null;
  params: Record<string, number | boolean> | null;
  message: string;
  error: ValidationIssue | null;
}

export interface ExportRequest {
  plant: PlantRequest;
  controller: ControllerRequest;
  fs_hz: number;
  name: string;
}

export interface ExportResponse {
  name: string;
  fs_hz: number;
  gain_scale: number | null;
  files: Record<string, string>;
  json: Record<string, unknown>;
}

export interface VizState {
  port: number | null;
  scenarios: string[];
  controllers: string[] | null;
  scenario: string | null;
}

export interface VizRequest {
  controllers: [string, string];
  scenario: string;
}
