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
}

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
  e: (number | null)[];
  y: (number | null)[];
  u: (number | null)[];
  cumulative_psd: { freq_hz: number[]; value: (number | null)[] };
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

/** One entry of a FastAPI 422 body: {"detail": [{"loc": [...], "msg": "...", "type": "..."}]}. */
export interface ValidationIssue {
  loc: (string | number)[];
  msg: string;
  type?: string;
}
