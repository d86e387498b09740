// Types of the ResetLab REST API: aliases of the types generated from its OpenAPI schema (generated/api.ts,
// `npm run gen:api`), narrowed where the app always sends or gets more than the schema promises. All angular
// frequencies sent to the API are in rad/s; frequencies of curves are in Hz (`freq_hz`).

import type { components } from "./generated/api";

type Schemas = components["schemas"];
/** `T` with the fields `K` present and not null: what the app always sends. */
type Sent<T, K extends keyof T> = Omit<T, K> & { [P in K]-?: NonNullable<T[P]> };
/** The app analyses presets only, so every controller in an answer has its preset's id (null: a custom one). */
type OfPreset<T extends { id: string | null }> = Omit<T, "id"> & { id: string };

export type ComplexSeries = Schemas["ComplexSeries"];
export type ParamSpec = Schemas["ParamSpec"];
export type PresetController = Schemas["PresetController"];
export type PresetsResponse = Schemas["PresetsResponse"];
export type PlantRequest = Schemas["PlantSpec"];
/** A preset by its id from GET /api/presets (a string there; the request schema lists the same ids). */
export type ControllerRequest = Omit<Sent<Schemas["ControllerSpec"], "params">, "preset"> & { preset: string };
export type FrequencyGrid = Schemas["GridSpec"];

export type AnalyzeRequest = Omit<Sent<Schemas["AnalyzeRequest"], "plant" | "grid" | "harmonics">, "controllers"> &
  { controllers: ControllerRequest[] };
export type Crossover = Schemas["Crossover"];
export type GainMargin = Schemas["GainMargin"];
/** null in a live answer (asked for with `margins: false`). */
export type Margins = Schemas["Margins"];
/** The fields of an analysis result the app asks for in every request besides margins and the closed loops
 * (`include`, requests.ts): present in its answers. */
export type AnsweredField = "gain_scale" | "df" | "hosidf" | "loop" | "harmonic_loops" | "loop_phase_deg";
export type AnalyzeField = NonNullable<Schemas["AnalyzeRequest"]["include"]>[number];
export type AnalyzeResult = OfPreset<Omit<Schemas["AnalyzeResult"], AnsweredField> &
  Required<Pick<Schemas["AnalyzeResult"], AnsweredField>>>;
/** Closed-loop error harmonics of a reset loop for a unit sine input, and the pseudo-sensitivity S∞. */
export type ClosedLoop = Schemas["ClosedLoop"];
export type AnalyzeResponse = Omit<Schemas["AnalyzeResponse"], "results"> & { results: AnalyzeResult[] };

export type ScenarioRequest = Schemas["ScenarioSpec"];
export type ScenarioKind = ScenarioRequest["kind"] & string;
export type ScenarioTarget = Schemas["ClosedLoopCheckRequest"]["target"] & string;
export type SimulationSignal = NonNullable<Schemas["SimulateRequest"]["signals"]>[number];
export type SimulateRequest = Omit<Sent<Schemas["SimulateRequest"], "plant" | "scenario" | "max_points" | "signals">,
  "controllers"> & { controllers: ControllerRequest[] };
export type SimulationMetrics = Schemas["SimulationMetrics"];
export type SimulationResult = OfPreset<Schemas["SimulationResult"]>;
export type SimulateResponse = Omit<Schemas["SimulateResponse"], "results" | "fs_hz"> &
  Partial<Pick<Schemas["SimulateResponse"], "fs_hz">> & { results: SimulationResult[] };

export type TableRequest = Schemas["TableRequest"];
export type TableCell = Schemas["TableCell"];
export type TableResponse = Schemas["TableResponse"];

export type ClosedLoopCheckRequest = Omit<Sent<Schemas["ClosedLoopCheckRequest"], "plant">, "controllers"> &
  { controllers: ControllerRequest[] };
export type ClosedLoopCheckPoint = Schemas["ClosedLoopCheckPoint"];
export type ClosedLoopCheckResult = OfPreset<Schemas["ClosedLoopCheckResult"]>;
export type ClosedLoopCheckResponse = Omit<Schemas["ClosedLoopCheckResponse"], "results"> &
  { results: ClosedLoopCheckResult[] };

export type DesignSolveFor = Schemas["DesignCglpResponse"]["solve_for"];
export type DesignCglpRequest = Sent<Schemas["CglpDesignRequest"], "plant" | "params">;
export type DesignCglpResponse = Schemas["DesignCglpResponse"];
export type DesignTriggerRequest = Omit<Sent<Schemas["TriggerDesignRequest"], "plant">, "controller"> &
  { controller: ControllerRequest };
export type DesignTriggerResponse = Schemas["DesignTriggerResponse"];
export type TriggerBandPoint = Schemas["TriggerBandPoint"];

/** One entry of a FastAPI 422 body; the app's own issues (e.g. a network error) have no `type`. */
export type ValidationIssue = Omit<Schemas["ValidationIssue"], "type"> & { type?: string };

export type StabilityRequest = Omit<Sent<Schemas["StabilityRequest"], "plant">, "controllers"> &
  { controllers: ControllerRequest[] };
export type StabilityVerdict = Schemas["StabilityResult"]["verdict"];
export type StabilityResult = OfPreset<Schemas["StabilityResult"]>;
export type StabilityResponse = Omit<Schemas["StabilityResponse"], "results"> & { results: StabilityResult[] };

export type TuneRequest = Sent<Schemas["TuneRequest"], "plant" | "params">;
export type TuneStarted = Schemas["TuneStarted"];
export type TunePoint = Schemas["TunePoint"];
export type TuneStatus = Schemas["TuneStatus"];

export type ExportRequest = Omit<Sent<Schemas["ExportRequest"], "plant">, "controller"> & { controller: ControllerRequest };
export type ExportResponse = Schemas["ExportResponse"];

export type HealthResponse = Schemas["HealthResponse"];
export type VizState = Schemas["VizState"];
/** The two animated controllers by their preset ids (see ControllerRequest). */
export type VizRequest = Omit<Schemas["VizRequest"], "controllers"> & { controllers: [string, string] };

export type SweepRequest = Omit<Sent<Schemas["SweepRequest"], "plant" | "metrics">, "controller"> &
  { controller: ControllerRequest };
export type SweepStarted = Schemas["SweepStarted"];
export type SweepStatus = Schemas["SweepStatus"];
