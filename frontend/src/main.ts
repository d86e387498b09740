// ResetLab browser tuning session: one store → API client (latest-wins channels) → uPlot charts and tables.

import "uplot/dist/uPlot.min.css";
import "./style.css";
import uPlot from "uplot";
import { api, ApiError, issueTarget, live } from "./api";
import { controllerStyle } from "./controllers";
import { frequencyCurvesCsv, PHASE_ANCHOR_DEG } from "./export";
import { decodeDesign, encodeDesign } from "./hash";
import {
  isIdenticallyZero, magnitudeDb, phaseDeg, sensitivityDb, unitLabel, unwrapDeg, freqHzToDisplay,
} from "./numeric";
import { LatestRequestChannel, type Submission } from "./scheduler";
import { DependencyMap, mergeAnalysis } from "./dependency";
import { LruCache, perObject } from "./memo";
import { controllerFingerprint, hashString } from "./simcache";
import {
  defaultDesign, designFromFile, designToFile, HARMONIC_ORDERS, plantRequest, plantSupportsTimeDomain,
  specFromPresets, type DesignSpec, type DesignState, type FrequencyUnit, type HarmonicOrder,
} from "./state";
import { DesignStore, type Change } from "./store";
import type {
  AnalyzeRequest, AnalyzeResponse, ComplexSeries, PresetsResponse, ScenarioRequest, ScenarioTarget, SimulateRequest,
  SimulateResponse, SimulationResult, SimulationSignal, ValidationIssue,
} from "./types";
import { LineChart, NyquistChart, type CurveSpec } from "./ui/charts";
import { download, el, setProp, setText, setHidden } from "./ui/dom";
import { BodeHandles } from "./ui/handles";
import { ControllerToggles, PlantPanel, ScenarioPanel } from "./ui/panels";
import { ParamPanel } from "./ui/params";
import { MarginsTable, TimeMetricsTable, VibrationTable } from "./ui/tables";
import { ClosedLoopPanel } from "./ui/closedloop";
import { DesignHelper } from "./ui/design";
import { CHECK_HARMONICS, isResetResult } from "./closedloop";
import { TunePanel } from "./ui/tune";
import { ExportPanel } from "./ui/codeexport";
import { Stage3dPanel } from "./ui/stage3d";
import type { StabilityView } from "./ui/tables";

/** Frequency grid of every analysis: wide enough for ω_b = 0.01 Hz and the plant's delay (< 90° of delay phase per point). */
const FREQUENCY_GRID = { f_min_hz: 1e-3, f_max_hz: 1e4, points: 320 };
const SAMPLE_RATE_HZ = 10_000;
const MAX_TIME_POINTS = 2000;
/** While dragging, fewer points (min/max decimated, so peaks stay): a quarter of the JSON to encode and parse. */
const LIVE_MAX_TIME_POINTS = 500;
/** Each time plot asks only for the signal it draws. */
const PLOT_SIGNALS: Record<TimeChannelName, SimulationSignal[]> = { step: ["y"], sine: ["e"], noise: ["cumulative_psd"] };
/** Short horizons while dragging, so time plots keep up; the full ones come on release. */
const LIVE_DURATION_S = { step: 0.05, sine: 0.5 };
/** While dragging, time plots are asked for at most this often, so the frequency plots keep the server. */
const LIVE_TIME_INTERVAL_MS = 100;
/** Simulated while dragging; the noise spectrum needs a long record and follows on release. */
const LIVE_TIME_CHANNELS = ["step", "sine"] as const;

type TimeChannelName = "step" | "sine" | "noise";

/** An analysis of the full design; during a drag `body` may ask only for the controllers that change. */
interface AnalyzeJob {
  full: AnalyzeRequest;
  body: AnalyzeRequest;
  /** The full answer the partial one is merged into (null when `body` is `full`). */
  base: AnalyzeResponse | null;
}

/** A simulation request for the controllers missing from the cache, with every controller's cache key. */
interface TimeJob {
  body: SimulateRequest;
  /** Cache keys of all controllers, in the order of the analysis. */
  keys: string[];
  /** Cache keys of the controllers in body.controllers, in that order. */
  missing: string[];
}
type ChannelName = "analyze" | TimeChannelName;
/** One-off requests the user starts (not channels): shown in the busy indicator too. */
type TaskName = "check" | "design" | "stability" | "tune" | "export";
/** Padé order of the plant delay in the stability test. */
const STABILITY_PADE_ORDER = 3;

/** Timestamps for the latency bench and the browser tests: store revisions and what was drawn. */
interface Trace {
  changes: { revision: number; live: boolean; t: number }[];
  draws: { channel: ChannelName; revision: number; live: boolean; t: number }[];
  /** Main-thread time spent handling changes and drawing, for the bench. */
  work: { task: string; ms: number; t: number }[];
  /** Answers of the live socket: the server's time and the round trip, for the bench. */
  live: { path: string; serverMs: number; roundTripMs: number; t: number }[];
  /** Per chart: drag steps drawn over the kept base and uPlot redraws that made one (ui/charts CurveOverlay). */
  overlays: Record<string, { overBase: number; newBase: number }>;
}

declare global {
  interface Window {
    __resetlabTrace?: Trace;
  }
}

// The curves of controllers an answer did not recompute stay the same arrays, so the charts reuse their paths
// (see reusingPaths in ui/charts.ts).
const magnitudeDbOf = perObject(magnitudeDb);
const unwrappedPhaseDegOf = perObject((loop: ComplexSeries) => unwrapDeg(phaseDeg(loop), PHASE_ANCHOR_DEG));
const sensitivityDbOf = perObject(sensitivityDb);

const TRACE_LIMIT = 5000;
const trace: Trace = { changes: [], draws: [], work: [], live: [], overlays: {} };
window.__resetlabTrace = trace;

/** Run `fn` and record how long it took on the main thread. */
function timed<T>(task: string, fn: () => T): T {
  const started = performance.now();
  try {
    return fn();
  } finally {
    pushBounded(trace.work, { task, ms: performance.now() - started, t: started });
  }
}

function pushBounded<T>(list: T[], item: T): void {
  list.push(item);
  if (list.length > TRACE_LIMIT) list.splice(0, list.length - TRACE_LIMIT);
}

class App {
  private readonly spec: DesignSpec;
  private readonly defaults: DesignState;
  private readonly store: DesignStore;
  private readonly params: ParamPanel;
  private readonly toggles: ControllerToggles;
  private readonly plantPanel: PlantPanel;
  private readonly scenarioPanel: ScenarioPanel;
  private readonly margins: MarginsTable;
  private readonly timeMetrics: TimeMetricsTable;
  private readonly vibration: VibrationTable;
  private readonly closedLoop: ClosedLoopPanel;
  private readonly designHelper: DesignHelper;
  private readonly tunePanel: TunePanel;
  /** The last analysis that carried closed_loop (a committed one): drawn in the pseudo-sensitivity plot. */
  private closedLoopAnalysis: AnalyzeResponse | null = null;
  private displayedGrid: { freqHz: number[]; units: FrequencyUnit; x: number[] } | null = null;
  private stabilityAbort: AbortController | null = null;
  private stabilityKey = "";
  private readonly busyTasks = new Set<TaskName>();
  private readonly charts: {
    magnitude: LineChart; phase: LineChart; harmonic: LineChart; sensitivity: LineChart; nyquist: NyquistChart;
    step: LineChart; sine: LineChart; cpsd: LineChart;
  };
  private readonly analyzeChannel: LatestRequestChannel<AnalyzeJob, AnalyzeResponse>;
  private readonly dependencies = new DependencyMap();
  private readonly timeChannels: Record<TimeChannelName, LatestRequestChannel<TimeJob, SimulateResponse>>;
  private readonly simulationCache = new LruCache<SimulationResult>(120);
  /** Live (partial) answers by request: a drag back over positions it has visited is drawn without a round trip. */
  private readonly liveAnswers = new LruCache<AnalyzeResponse>(128);
  private readonly lastRequestKey = new Map<ChannelName, string>();
  private readonly issues = new Map<ChannelName, ValidationIssue[]>();
  private readonly busyChannels = new Set<ChannelName>();
  /** The channels marked busy on screen: busyChannels, and while dragging those that were busy in the drag. */
  private busyShown = new Set<ChannelName>();
  private readonly busyIndicator: HTMLElement;
  private readonly generalError: HTMLElement;
  private readonly notice: HTMLElement;
  private analysis: AnalyzeResponse | null = null;
  /** The analysis drawn last, with the request it answers: time plots are simulated for the same design. */
  private latestAnalysis: { request: AnalyzeRequest; revision: number; fingerprints: string[] } | null = null;
  /** Whether the last change was part of a drag (short time horizons). */
  private dragging = false;
  private lastLiveTimeRequestAt = -Infinity;
  private liveTimeTimer: number | null = null;
  private simulations: Partial<Record<TimeChannelName, SimulateResponse>> = {};
  private writtenHash = "";

  constructor(private readonly presets: PresetsResponse, root: HTMLElement) {
    this.spec = specFromPresets(presets);
    this.defaults = defaultDesign(this.spec);
    const decoded = decodeDesign(location.hash, this.defaults, this.spec);
    this.store = new DesignStore(decoded.design);

    // ---- layout
    this.busyIndicator = el("div", { id: "busy", class: "busy", role: "status", "aria-live": "polite" }, "idle");
    this.generalError = el("div", { id: "api-error", class: "banner error", role: "alert", hidden: true });
    this.notice = el("div", { id: "notice", class: "banner notice", role: "status", hidden: true });
    const toolbar = this.buildToolbar();
    const header = el("header", { class: "app-header" }, el("h1", {}, "ResetLab"),
      el("span", { class: "subtitle" }, "loop shaping of reset controllers (Akyüz, Saikumar & HosseinNia 2019)"),
      toolbar, this.busyIndicator);

    const paramSection = el("section", { class: "panel-section", "aria-label": "Parameters" }, el("h2", {}, "Parameters"));
    const designSection = el("section", { class: "panel-section", "aria-label": "CgLp design helper" },
      el("h2", {}, "CgLp design helper"));
    const controllerSection = el("section", { class: "panel-section", "aria-label": "Controllers" }, el("h2", {}, "Controllers"));
    const plantSection = el("section", { class: "panel-section", "aria-label": "Plant" }, el("h2", {}, "Plant"));
    const scenarioSection = el("section", { class: "panel-section", "aria-label": "Vibration scenario" },
      el("h2", {}, "Vibration scenario"));
    const exportSection = el("section", { class: "panel-section", "aria-label": "Export controller" },
      el("h2", {}, "Export controller"));
    const aside = el("aside", { class: "controls", "aria-label": "Controls" },
      paramSection, designSection, controllerSection, plantSection, scenarioSection, exportSection);

    const frequencyGrid = el("div", { class: "chart-grid" });
    const timeGrid = el("div", { class: "chart-grid" });
    const marginsHost = el("div", { class: "table-host" });
    const timeMetricsHost = el("div", { class: "table-host" });
    const vibrationHost = el("div", { class: "table-host" });
    const tuneHost = el("div", { class: "table-host" });
    const stageHost = el("div", {});
    const main = el("main", { class: "plots" }, this.generalError, this.notice,
      el("h2", {}, "Frequency domain (describing function)"), frequencyGrid, marginsHost,
      el("h2", {}, "Time domain (closed-loop simulation at 10 kHz)"), timeGrid, timeMetricsHost,
      el("h2", {}, "Vibration matrix (paper Table 1)"), vibrationHost,
      el("h2", {}, "Tune CgLp for the vibration spectrum"), tuneHost,
      el("h2", {}, "Stage in 3D"), stageHost);
    root.replaceChildren(header, el("div", { class: "layout" }, aside, main));

    // ---- panels
    this.params = new ParamPanel(paramSection, this.spec, this.store);
    this.toggles = new ControllerToggles(controllerSection, presets.controllers, this.store);
    this.plantPanel = new PlantPanel(plantSection, this.store, this.stageHint());
    this.scenarioPanel = new ScenarioPanel(scenarioSection, this.store);

    // ---- charts
    const onToggle = (id: string, shown: boolean) => {
      if (this.store.state.visible[id] !== shown) this.store.setVisible(id, shown);
    };
    const frequencyChart = (key: string, title: string, yLabel: string, heightPx = 260, clamp: [number?, number?] = []) =>
      new LineChart(frequencyGrid, { key, title, yLabel, logX: true, heightPx, syncKey: "frequency", onToggle,
        yClampMin: clamp[0], yClampMax: clamp[1] });
    const timeChart = (key: string, title: string, yLabel: string, logX = false) =>
      new LineChart(timeGrid, { key, title, yLabel, logX, heightPx: 240, spanGaps: true, onToggle });
    this.charts = {
      magnitude: frequencyChart("bode-magnitude", "Open loop |L| = |DF·P| (drag ω_i, ω_I2, ω_r, ω_b)", "|L| (dB)", 300, [-120, 200]),
      phase: frequencyChart("bode-phase", "Open loop phase ∠L (unwrapped)", "∠L (°)", 260, [-450, 45]),
      harmonic: frequencyChart("harmonic", "Harmonic", "dB", 240, [-200, 200]),
      sensitivity: frequencyChart("sensitivity", "Sensitivity |1/(1+L)|", "|S| (dB)", 240, [-150, 40]),
      nyquist: new NyquistChart(frequencyGrid, { key: "nyquist", title: "Nyquist of the DF loop L", heightPx: 280 }),
      step: timeChart("step", "Step response (reference 1 µm)", "y (µm)"),
      sine: timeChart("sine-error", "Error, sine scenario", "e (µm)"),
      cpsd: timeChart("cpsd", "Cumulative PSD of e, band-limited noise", "µm²", true),
    };
    new BodeHandles(this.charts.magnitude, this.store, this.spec);
    for (const chart of Object.values(this.charts)) trace.overlays[chart.options.key] = chart.overlay.counts;

    // ---- closed loop (pseudo-sensitivity and its check against simulation), next to the DF sensitivity
    this.closedLoop = new ClosedLoopPanel(frequencyGrid, {
      curveStyle: (id, index) => this.curveStyle(id, index),
      onToggle,
      runCheck: (freqHz, target, signal) => this.runClosedLoopCheck(freqHz, target, signal),
      onBusy: (busy) => this.setTaskBusy("check", busy),
    });
    frequencyGrid.insertBefore(this.closedLoop.container, this.charts.nyquist.card);
    this.closedLoop.setDesignKey(this.checkKey(this.store.state));

    // ---- design helper
    this.designHelper = new DesignHelper(designSection, this.store, this.spec, async (targetLeadDeg, solveFor, signal) => {
      const design = this.store.state;
      const params = { ...design.params };
      const plant = plantRequest(design.plant);
      this.setTaskBusy("design", true);
      try {
        const response = await api.designCglp({ plant, params, target_lead_deg: targetLeadDeg, solve_for: solveFor }, signal);
        return { response, params, plantKey: JSON.stringify(plant) };
      } finally {
        this.setTaskBusy("design", false);
      }
    }, () => JSON.stringify(plantRequest(this.store.state.plant)));

    // ---- tables
    this.margins = new MarginsTable(marginsHost, presets.controllers);
    this.timeMetrics = new TimeMetricsTable(timeMetricsHost, presets.controllers);
    this.vibration = new VibrationTable(vibrationHost, presets.controllers, async (signal) => {
      const design = this.store.state;
      const response = await api.table({ plant: plantRequest(design.plant), params: design.params }, signal);
      return response.cells;
    });

    // ---- tuning, export, 3D view
    this.tunePanel = new TunePanel(tuneHost, this.store, this.spec, {
      request: (form) => {
        const design = this.store.state;
        return { plant: plantRequest(design.plant), params: { ...design.params }, pm_floor_deg: form.pm_floor_deg,
          rms: form.rms, band_hz: [...design.scenario.noiseBandHz] as [number, number], duration_s: form.duration_s,
          seed: form.seed, maxiter: form.maxiter, popsize: form.popsize };
      },
      unavailable: () => plantSupportsTimeDomain(this.store.state.plant) ? null
        : "tuning simulates the loop: a measured FRF has no time-domain model (use the stage model or a transfer function)",
      plantKey: () => JSON.stringify(plantRequest(this.store.state.plant)),
      start: (request, signal) => api.tune(request, signal),
      poll: (jobId, signal) => api.tuneStatus(jobId, signal),
      onBusy: (busy) => this.setTaskBusy("tune", busy),
    });
    new ExportPanel(exportSection, presets.controllers, {
      request: (id, fsHz, name) => {
        const design = this.store.state;
        return { plant: plantRequest(design.plant), controller: { preset: id, params: { ...design.params } },
          fs_hz: fsHz, name };
      },
      run: async (request, signal) => {
        this.setTaskBusy("export", true);
        try {
          return await api.exportController(request, signal);
        } finally {
          this.setTaskBusy("export", false);
        }
      },
      onBusy: () => undefined,
    });
    new Stage3dPanel(stageHost, presets.controllers, {
      get: (signal) => api.viz(signal),
      set: (request, signal) => api.setViz(request, signal),
    });

    // ---- channels
    this.analyzeChannel = new LatestRequestChannel((job, signal) => this.runAnalysis(job, signal), {
      onResult: (answer, submission) => {
        const job = submission.request;
        let response = job.base ? mergeAnalysis(job.base, answer) : answer;
        if (job.body.margins === false && this.analysis) {
          // a live answer has no margins: keep the last known ones per controller until the release
          const known = new Map(this.analysis.results.map((r) => [r.id, r.margins]));
          response = { ...response, results: response.results.map((r) =>
            (r.margins ? r : { ...r, margins: known.get(r.id) ?? { crossovers: [], gain_margins: [], peak_sensitivity_db: null } })) };
        }
        const fingerprints = timed("fingerprint", () => response.results.map(controllerFingerprint));
        const previous = this.latestAnalysis;
        if (previous && !job.base) this.dependencies.learn(previous.request, previous.fingerprints, job.full, fingerprints);
        this.analysis = response;
        if (job.body.closed_loop !== false) this.closedLoopAnalysis = response;
        this.latestAnalysis = { request: job.full, revision: submission.revision, fingerprints };
        this.setIssues("analyze", []);
        timed("draw frequency", () => this.drawFrequency());
        this.traceDraw("analyze", { ...submission, request: null });
        this.requestTime(submission.revision);
      },
      onError: (error) => this.onChannelError("analyze", error),
      onBusyChange: (busy) => this.setBusy("analyze", busy),
    });
    const timeChannel = (name: TimeChannelName) =>
      new LatestRequestChannel<TimeJob, SimulateResponse>((job, signal) => api.simulate(job.body, signal), {
        onResult: (response, submission) => {
          const job = submission.request;
          this.cacheSimulations(job, response);
          this.showSimulation(name, job.keys, submission);
          if (!submission.live && name !== "noise") this.prefetchLiveTime(name);
        },
        onError: (error) => this.onChannelError(name, error),
        onBusyChange: (busy) => this.setBusy(name, busy),
      });
    this.timeChannels = { step: timeChannel("step"), sine: timeChannel("sine"), noise: timeChannel("noise") };

    this.store.subscribe((design, change) => timed("change", () => this.onChange(design, change)));
    this.store.onGrab((param) => timed("grab", () => this.prepareDrag(param)));
    window.addEventListener("hashchange", () => this.onHashChange());
    if (decoded.problems.length) this.showNotice(`Link partly ignored: ${decoded.problems.join("; ")}`);
    this.writeHash(this.store.state);
    this.requestAnalysis(this.store.state, this.store.revision, false);
    this.requestStability(this.store.state);
    this.updateTimeMessages(this.store.state);
    this.refreshPanels(this.store.state);
  }

  // ------------------------------------------------------------------ toolbar

  private buildToolbar(): HTMLElement {
    const unitsGroup = el("div", { class: "segmented", role: "radiogroup", "aria-label": "Frequency unit" });
    for (const [value, text] of [["hz", "Hz"], ["rad_s", "rad/s"]] as const) {
      const id = `units-${value}`;
      const radio = el("input", { type: "radio", name: "units", id, value, "data-units": value });
      radio.addEventListener("change", () => radio.checked && this.store.update({ units: value }));
      unitsGroup.append(radio, el("label", { for: id }, text));
    }
    const harmonicSelect = el("select", { id: "harmonic-n", "data-harmonic": "" },
      ...HARMONIC_ORDERS.map((n) => el("option", { value: n }, `n = ${n}`)));
    harmonicSelect.addEventListener("change", () =>
      this.store.update({ harmonicN: Number(harmonicSelect.value) as HarmonicOrder }));

    const button = (action: string, text: string, title: string, onClick: () => void) => {
      const b = el("button", { type: "button", "data-action": action, title }, text);
      b.addEventListener("click", onClick);
      return b;
    };
    const loadInput = el("input", { type: "file", accept: ".json,application/json", id: "load-design",
      "data-action": "load", class: "visually-hidden" });
    loadInput.addEventListener("change", async () => {
      const file = loadInput.files?.[0];
      if (!file) return;
      const { design, problems } = designFromFile(await file.text(), this.defaults, this.spec);
      this.params.clearLocalErrors();
      this.store.update(design);
      this.showNotice(problems.length ? `Loaded ${file.name} with problems: ${problems.join("; ")}` : `Loaded ${file.name}`);
      loadInput.value = "";
    });
    return el("div", { class: "toolbar" },
      el("span", { class: "toolbar-label" }, "units"), unitsGroup,
      el("label", { for: "harmonic-n", class: "toolbar-label" }, "harmonic"), harmonicSelect,
      button("defaults", "paper defaults", "Reset every parameter to the paper's §4.1 values", () => {
        this.params.clearLocalErrors();
        this.store.update({ params: { ...this.defaults.params } });
      }),
      button("copy-link", "copy link", "Copy a link to this design", () => this.copyLink()),
      button("save", "save design", "Download the design as JSON", () =>
        download("resetlab-design.json", designToFile(this.store.state), "application/json")),
      el("label", { for: "load-design", class: "button", tabindex: 0, role: "button",
        title: "Load a design JSON file" }, "load design"), loadInput,
      button("export-csv", "export CSV", "Download the current frequency curves", () => this.exportCsv()),
    );
  }

  private copyLink(): void {
    const link = location.href;
    if (!navigator.clipboard) {
      this.showNotice(`Link: ${link}`);
      return;
    }
    navigator.clipboard.writeText(link).then(
      () => this.showNotice("Link copied to the clipboard."),
      () => this.showNotice(`Link: ${link}`),
    );
  }

  private exportCsv(): void {
    if (!this.analysis) return this.showNotice("Nothing to export yet.");
    const design = this.store.state;
    const ids = this.presets.controllers.map((c) => c.id).filter((id) => design.visible[id]);
    download("resetlab-curves.csv", frequencyCurvesCsv(this.analysis, ids, design.harmonicN), "text/csv");
  }

  /** What a closed-loop check depends on besides its frequencies: plant and parameters. */
  private checkKey(design: DesignState): string {
    return JSON.stringify([plantRequest(design.plant), design.params]);
  }

  /** POST /api/closed_loop_check for the visible reset controllers of the current design. */
  private async runClosedLoopCheck(freqHz: number[], target: ScenarioTarget, signal: AbortSignal) {
    const design = this.store.state;
    if (!plantSupportsTimeDomain(design.plant)) {
      throw new Error("the check simulates the loop: a measured FRF has no time-domain model (use the stage model or a transfer function)");
    }
    const analysis = this.analysis;
    if (!analysis) throw new Error("no analysis yet: wait for the plots");
    const resetIds = new Set(analysis.results.filter(isResetResult).map((result) => result.id));
    const controllers = this.controllerRequests(design)
      .filter((controller) => resetIds.has(controller.preset) && design.visible[controller.preset]);
    if (controllers.length === 0) throw new Error("no visible reset controller to check: show one in Controllers");
    const key = this.checkKey(design);
    const response = await api.closedLoopCheck({ plant: plantRequest(design.plant), controllers, freq_hz: freqHz,
      harmonics: CHECK_HARMONICS, target }, signal);
    return { response, target, key };
  }

  private stageHint(): { num?: number[]; den?: number[]; delay_s?: number } | null {
    for (const plant of this.presets.plants) {
      const candidate = plant as { num?: unknown; den?: unknown; delay_s?: unknown };
      if (Array.isArray(candidate.num) && Array.isArray(candidate.den)) {
        return { num: candidate.num as number[], den: candidate.den as number[],
          delay_s: typeof candidate.delay_s === "number" ? candidate.delay_s : 0 };
      }
    }
    return null;
  }

  // ------------------------------------------------------------------ state → requests

  private onChange(design: DesignState, change: Change): void {
    pushBounded(trace.changes, { revision: change.revision, live: change.live, t: performance.now() });
    document.body.dataset.revision = String(change.revision);
    const parts = change.parts;
    const commit = parts.size === 0;
    this.dragging = change.live;
    if (commit || parts.has("params") || parts.has("plant") || parts.has("harmonicN")) {
      this.requestAnalysis(design, change.revision, change.live);
    }
    if (parts.has("plant")) this.updateTimeMessages(design);
    if (!change.live && (commit || parts.has("params") || parts.has("plant"))) this.requestStability(design);
    else if (change.live && parts.has("params")) this.markStabilityStale(design);
    // Time plots follow the analysis; without a parameter change (scenario edit, end of a drag) they are
    // requested now, for the analysis already drawn, if it describes the current design.
    const analysisCurrent = this.latestAnalysis !== null &&
      JSON.stringify(this.latestAnalysis.request) === JSON.stringify(this.analyzeRequestFor(design));
    if (analysisCurrent && (commit || parts.has("scenario"))) this.requestTime(change.revision);
    if (parts.has("params") || parts.has("plant")) {
      this.vibration.markStale();
      this.closedLoop.setDesignKey(this.checkKey(design));
    }
    if (parts.has("visible") || parts.has("units") || parts.has("harmonicN")) {
      this.drawFrequency();
      for (const name of ["step", "sine", "noise"] as const) this.drawTime(name);
    }
    if (parts.has("plant")) this.dropIssues((issue) => issueTarget(issue.loc).kind === "plant");
    if (parts.has("scenario")) this.dropIssues((issue) => issueTarget(issue.loc).kind === "scenario");
    this.refreshPanels(design);
    if (!change.live) {
      this.writeHash(design);
      this.showBusy(); // the end of a drag: only what is still computing stays marked
    }
  }

  /**
   * A slider or handle of `param` was pressed. When it is known which controllers `param` enters, the frequency
   * plots draw their bases without those controllers' curves now, before the first step of the drag, whose answer
   * is then drawn over them like every later one (ui/charts CurveOverlay).
   */
  private prepareDrag(param: string): void {
    const request = this.latestAnalysis?.request;
    const ids = request ? this.dependencies.of(request, param) : null;
    if (!ids) return;
    const changing = new Set(ids);
    for (const chart of [this.charts.magnitude, this.charts.phase, this.charts.harmonic, this.charts.sensitivity,
      this.charts.nyquist]) chart.prepareOverlay(changing);
  }

  private refreshPanels(design: DesignState): void {
    this.params.refresh(design);
    this.designHelper.refresh(design);
    this.tunePanel.refresh(design);
    this.toggles.refresh(design);
    this.plantPanel.refresh(design);
    this.scenarioPanel.refresh(design);
    document.querySelectorAll<HTMLInputElement>("[data-units]").forEach((radio) => {
      setProp(radio, "checked", radio.value === design.units);
    });
    const harmonic = document.querySelector<HTMLSelectElement>("[data-harmonic]");
    if (harmonic) setProp(harmonic, "value", String(design.harmonicN));
  }

  /** What the stability test depends on: plant and parameters (all eight controllers are tested). */
  private stabilityKeyFor(design: DesignState): string {
    return JSON.stringify([plantRequest(design.plant), design.params]);
  }

  /** POST /api/stability for a committed design (never during a drag); a FRF plant has no model to test. */
  private requestStability(design: DesignState): void {
    const key = this.stabilityKeyFor(design);
    if (key === this.stabilityKey) {
      this.margins.setStabilityStale(false);
      return;
    }
    this.stabilityKey = key;
    this.stabilityAbort?.abort();
    if (design.plant.kind === "frd") {
      this.stabilityAbort = null;
      this.setTaskBusy("stability", false);
      this.margins.renderStability({ kind: "error", text: "needs a model",
        title: "The H_β stability test needs a state-space model of the plant; a measured FRF has none " +
          "(use the stage model or a transfer function)." });
      return;
    }
    const abort = new AbortController();
    this.stabilityAbort = abort;
    this.margins.setStabilityStale(true);
    this.setTaskBusy("stability", true);
    api.stability({ plant: plantRequest(design.plant), controllers: this.controllerRequests(design),
      pade_order: STABILITY_PADE_ORDER }, abort.signal).then(
      (response) => this.margins.renderStability({ kind: "results", results: response.results }),
      (error: unknown) => {
        if (abort.signal.aborted) return;
        this.stabilityKey = ""; // allow a retry on the next commit
        const view: StabilityView = error instanceof ApiError && error.status === 422 &&
          error.issues.some((issue) => issue.loc.includes("plant"))
          ? { kind: "error", text: "needs a model", title: error.issues.map((issue) => issue.msg).join("; ") }
          : { kind: "error", text: "test failed", title: describeApiError(error) };
        this.margins.renderStability(view);
      },
    ).finally(() => {
      if (this.stabilityAbort === abort) {
        this.stabilityAbort = null;
        this.setTaskBusy("stability", false);
      }
    });
  }

  /** During a drag the verdicts describe the design before it: dim them until the release re-tests. */
  private markStabilityStale(design: DesignState): void {
    this.margins.setStabilityStale(this.stabilityKeyFor(design) !== this.stabilityKey);
  }

  private controllerRequests(design: DesignState) {
    return this.presets.controllers.map((controller) => ({ preset: controller.id, params: { ...design.params } }));
  }

  private analyzeRequestFor(design: DesignState): AnalyzeRequest {
    return {
      plant: plantRequest(design.plant),
      controllers: this.controllerRequests(design),
      grid: FREQUENCY_GRID,
      harmonics: design.harmonicN, // highest odd order: the response holds 3 … n
    };
  }

  /**
   * A live job the client can answer is answered here: from an earlier answer to the same request, or, needing no
   * controller, from its base (the design the plots show). Through the channel all the same, so that an answer
   * still in flight for another design cannot land after it.
   */
  private runAnalysis(job: AnalyzeJob, signal: AbortSignal): Promise<AnalyzeResponse> {
    if (job.base === null) return api.analyze(job.body, signal);
    if (job.body.controllers.length === 0) return Promise.resolve({ freq_hz: job.base.freq_hz, results: [] });
    const key = hashString(JSON.stringify(job.body));
    const known = this.liveAnswers.get(key);
    if (known) return Promise.resolve(known);
    return api.analyze(job.body, signal).then((answer) => {
      this.liveAnswers.put(key, answer);
      return answer;
    });
  }

  private requestAnalysis(design: DesignState, revision: number, live: boolean): void {
    const full = this.analyzeRequestFor(design);
    // While dragging, the closed-loop harmonics (~40 % of the answer) are left out: the pseudo-sensitivity
    // plot keeps the last committed analysis until the release asks for the full one.
    // Margins are left out too (the table keeps the last committed ones, refreshed on release).
    // Only the controllers the dragged parameter enters are asked for; none when the drag comes back onto the
    // design the plots show (a quick reversal, the answer to the step away still on its way): until 2026-12-13
    // that asked for all eight, over HTTP.
    let job: AnalyzeJob = { full, body: live ? { ...full, closed_loop: false, margins: false } : full, base: null };
    const previous = this.latestAnalysis;
    if (live && previous && this.analysis) {
      const needed = this.dependencies.needed(previous.request, full);
      if (needed) {
        job = { full, base: this.analysis, body: { ...full, closed_loop: false, margins: false,
          controllers: full.controllers.filter((c) => needed.includes(c.preset)) } };
      }
    }
    // A live answer lacks closed_loop, so the committed request after it is a different one.
    this.submit("analyze", this.analyzeChannel, { request: job, revision, live },
      JSON.stringify(full) + (live ? "|live" : ""));
  }

  /**
   * Simulate the design of the latest analysis (step, sine, noise). Controllers whose simulation is cached
   * (same analysed response, plant and scenario) are not sent again; if all are cached the plot is drawn now.
   */
  private requestTime(revision: number): void {
    const analysis = this.latestAnalysis;
    const design = this.store.state;
    if (!analysis || !this.analysis || !this.simulable(analysis, design)) return;
    // While dragging, only the time plots on screen follow (the others catch up on release): off screen they
    // would take server and main-thread time from the frequency plots for nothing anyone sees.
    const channels = this.dragging ? LIVE_TIME_CHANNELS.filter((name) => this.timeChart(name).onScreen)
      : (["step", "sine", "noise"] as const);
    if (channels.length === 0) return;
    if (this.liveTimeTimer !== null) {
      clearTimeout(this.liveTimeTimer);
      this.liveTimeTimer = null;
    }
    if (this.dragging) {
      const waitMs = this.lastLiveTimeRequestAt + LIVE_TIME_INTERVAL_MS - performance.now();
      if (waitMs > 0) {
        this.liveTimeTimer = window.setTimeout(() => {
          this.liveTimeTimer = null;
          if (this.latestAnalysis) this.requestTime(this.latestAnalysis.revision);
        }, waitMs);
        return;
      }
      this.lastLiveTimeRequestAt = performance.now();
    }
    for (const name of channels) {
      const job = this.timeJob(name, analysis, design, this.dragging);
      const submission = { revision, live: this.dragging };
      if (job.missing.length === 0) {
        this.timeChannels[name].cancel(); // whatever is in flight is older than this
        this.lastRequestKey.delete(name);
        this.showSimulation(name, job.keys, { ...submission, request: null });
        continue;
      }
      this.submit(name, this.timeChannels[name], { ...submission, request: job }, JSON.stringify(job.body));
    }
  }

  /** Whether the design's plant, and the one the analysis was made for, have a time-domain model. */
  private simulable(analysis: { request: AnalyzeRequest }, design: DesignState): boolean {
    return plantSupportsTimeDomain(design.plant) && analysis.request.plant.kind !== "frd";
  }

  /** The simulation time plot `name` needs for the analysed design (short horizons when `live`). */
  private timeJob(name: TimeChannelName, analysis: { request: AnalyzeRequest; fingerprints: string[] },
    design: DesignState, live: boolean): TimeJob {
    const scenario = this.scenarioRequest(name, design, live);
    const maxPoints = live ? LIVE_MAX_TIME_POINTS : MAX_TIME_POINTS;
    const context = JSON.stringify([analysis.request.plant, scenario, SAMPLE_RATE_HZ, maxPoints, PLOT_SIGNALS[name]]);
    const keys = analysis.fingerprints.map((fingerprint) => `${fingerprint}|${hashString(context)}`);
    const missingAt = keys.flatMap((key, i) => (this.simulationCache.has(key) ? [] : [i]));
    const body: SimulateRequest = {
      plant: analysis.request.plant,
      controllers: missingAt.map((i) => analysis.request.controllers[i]),
      scenario,
      fs_hz: SAMPLE_RATE_HZ,
      quantization_um: 0,
      max_points: maxPoints,
      signals: PLOT_SIGNALS[name],
    };
    return { body, keys, missing: missingAt.map((i) => keys[i]) };
  }

  /**
   * A committed design's full-horizon step or sine plot is drawn: simulate, in the background, the short horizons
   * a drag would ask for, so that a drag's first time request is for the controllers it changes only, not all
   * eight (8 × 0.5 s of the sine scenario: 10–11 ms of server time on 2 free cores, 116 kB; one controller ~2 ms).
   * Only for plots on screen (a drag leaves the others alone). Not shown as busy: nothing waits for it. A prefetch
   * that fails leaves nothing cached; the drag asks again.
   */
  private prefetchLiveTime(name: (typeof LIVE_TIME_CHANNELS)[number]): void {
    const analysis = this.latestAnalysis;
    const design = this.store.state;
    if (!analysis || this.dragging || !this.timeChart(name).onScreen || !this.simulable(analysis, design)) return;
    const job = this.timeJob(name, analysis, design, true);
    if (job.missing.length === 0) return;
    api.simulate(job.body).then((response) => this.cacheSimulations(job, response), () => undefined);
  }

  /** Keep the answer's simulations under the cache keys of the controllers the job asked for. */
  private cacheSimulations(job: TimeJob, response: SimulateResponse): void {
    response.results.forEach((result, i) => {
      if (job.missing[i]) this.simulationCache.put(job.missing[i], result);
    });
  }

  /** Draw a time plot from the cache (every key of `keys` that is there). */
  private showSimulation(name: TimeChannelName, keys: string[], submission: Submission<unknown>): void {
    const results = keys.flatMap((key) => {
      const hit = this.simulationCache.get(key);
      return hit ? [hit] : [];
    });
    this.simulations[name] = { results };
    this.setIssues(name, []);
    timed(`draw ${name}`, () => this.drawTime(name));
    this.traceDraw(name, submission);
  }

  private scenarioRequest(name: TimeChannelName, design: DesignState, live: boolean): ScenarioRequest {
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

  private submit<Request, Response>(
    name: ChannelName,
    channel: LatestRequestChannel<Request, Response>,
    submission: Submission<Request>,
    key = JSON.stringify(submission.request),
  ): void {
    if (this.lastRequestKey.get(name) === key) return;
    this.lastRequestKey.set(name, key);
    channel.submit(submission);
  }

  // ------------------------------------------------------------------ errors and busy state

  private onChannelError(name: ChannelName, error: unknown): void {
    this.lastRequestKey.delete(name); // allow the same request again (e.g. after a network error)
    if (error instanceof ApiError) {
      this.setIssues(name, error.issues.length ? error.issues : [{ loc: [], msg: error.message }]);
    } else {
      const message = error instanceof TypeError ? `cannot reach the ResetLab server (${error.message})` : String(error);
      this.setIssues(name, [{ loc: [], msg: message }]);
    }
  }

  /** Show every channel's current API issues next to the controls that caused them. */
  private setIssues(name: ChannelName, issues: ValidationIssue[]): void {
    this.issues.set(name, issues);
    const paramErrors = new Map<string, string>();
    const plantErrors: string[] = [];
    const scenarioErrors: string[] = [];
    const generalErrors: string[] = [];
    for (const list of this.issues.values()) {
      for (const issue of list) {
        const target = issueTarget(issue.loc);
        if (target.kind === "param" && this.params.hasRow(target.name)) paramErrors.set(target.name, issue.msg);
        else if (target.kind === "plant") plantErrors.push(issue.msg);
        else if (target.kind === "scenario") scenarioErrors.push(issue.msg);
        else generalErrors.push(issue.loc.length ? `${issue.loc.join(".")}: ${issue.msg}` : issue.msg);
      }
    }
    this.params.setServerErrors(paramErrors);
    this.plantPanel.setServerError(plantErrors.length ? [...new Set(plantErrors)].join("; ") : null);
    this.scenarioPanel.setServerError(scenarioErrors.length ? [...new Set(scenarioErrors)].join("; ") : null);
    setHidden(this.generalError, generalErrors.length === 0);
    setText(this.generalError, [...new Set(generalErrors)].join("; "));
  }

  /** Forget issues that no longer describe the design (e.g. about a plant that was replaced). */
  private dropIssues(stale: (issue: ValidationIssue) => boolean): void {
    for (const [name, list] of this.issues) this.setIssues(name, list.filter((issue) => !stale(issue)));
  }

  private setBusy(name: ChannelName, busy: boolean): void {
    if (busy) this.busyChannels.add(name);
    else this.busyChannels.delete(name);
    this.showBusy();
  }

  private timeChart(name: TimeChannelName): LineChart {
    return name === "step" ? this.charts.step : name === "sine" ? this.charts.sine : this.charts.cpsd;
  }

  private setTaskBusy(name: TaskName, busy: boolean): void {
    if (busy) this.busyTasks.add(name);
    else this.busyTasks.delete(name);
    this.showBusy();
  }

  private showBusy(): void {
    // While dragging, a plot stays marked busy from its first request to the release: each step's request follows
    // the last answer within a frame or two, and the marks would flicker at the drag's rate (restyling six plot
    // cards and the indicator every time).
    if (this.dragging) this.busyShown = new Set([...this.busyShown, ...this.busyChannels]);
    else this.busyShown = new Set(this.busyChannels);
    const frequencyCharts = [this.charts.magnitude, this.charts.phase, this.charts.harmonic, this.charts.sensitivity,
      this.charts.nyquist, this.closedLoop.chart];
    for (const chart of frequencyCharts) chart.setBusy(this.busyShown.has("analyze"));
    for (const name of ["step", "sine", "noise"] as const) this.timeChart(name).setBusy(this.busyShown.has(name));
    const labels: Record<ChannelName | TaskName, string> = { analyze: "frequency", step: "step", sine: "sine",
      noise: "noise", check: "closed-loop check", design: "design helper", stability: "stability",
      tune: "tuning", export: "export" };
    const active = [...this.busyShown, ...this.busyTasks].map((name) => labels[name]);
    setText(this.busyIndicator, active.length ? `computing: ${active.join(", ")}…` : "idle");
    this.busyIndicator.toggleAttribute("data-busy", active.length > 0);
  }

  private showNotice(text: string): void {
    setHidden(this.notice, false);
    setText(this.notice, text);
  }

  private traceDraw(channel: ChannelName, submission: Submission<unknown>): void {
    // uPlot draws in a microtask; the frame after that is when the user sees it.
    requestAnimationFrame(() => {
      pushBounded(trace.draws, { channel, revision: submission.revision, live: submission.live, t: performance.now() });
      document.body.dataset[`drawn${channel[0].toUpperCase()}${channel.slice(1)}`] = String(submission.revision);
    });
  }

  // ------------------------------------------------------------------ hash

  private writeHash(design: DesignState): void {
    const hash = encodeDesign(design);
    if (hash === this.writtenHash) return;
    this.writtenHash = hash;
    history.replaceState(null, "", hash);
  }

  private onHashChange(): void {
    if (location.hash === this.writtenHash) return;
    const { design, problems } = decodeDesign(location.hash, this.defaults, this.spec);
    this.params.clearLocalErrors();
    this.store.update(design);
    if (problems.length) this.showNotice(`Link partly ignored: ${problems.join("; ")}`);
  }

  // ------------------------------------------------------------------ drawing

  private curveStyle(id: string, index: number) {
    const controller = this.presets.controllers.find((c) => c.id === id);
    return controllerStyle(id, index, controller?.name);
  }

  private drawFrequency(): void {
    const analysis = this.analysis;
    if (!analysis) return;
    const design = this.store.state;
    const x = this.frequencyAxis(analysis.freq_hz, design.units);
    const xLabel = `frequency (${unitLabel(design.units)})`;
    const curves = (values: (result: AnalyzeResponse["results"][number]) => CurveSpec["values"]) =>
      analysis.results.map((result, index): CurveSpec => {
        const style = this.curveStyle(result.id, index);
        return { id: result.id, label: style.name, colour: style.colour, dash: style.dash,
          values: values(result), show: design.visible[result.id] ?? true };
      });
    this.charts.magnitude.render(x, curves((r) => magnitudeDbOf(r.loop)), xLabel);
    this.charts.phase.render(x, curves((r) => unwrappedPhaseDegOf(r.loop)), xLabel);
    this.charts.sensitivity.render(x, curves((r) => sensitivityDbOf(r.loop)), xLabel);

    this.charts.nyquist.render(analysis.results.map((result, index) => {
      const style = this.curveStyle(result.id, index);
      return { id: result.id, label: style.name, colour: style.colour, dash: style.dash,
        re: result.loop.re, im: result.loop.im, show: design.visible[result.id] ?? true };
    }));
    this.margins.render(analysis.results, design);
    if (this.closedLoopAnalysis) this.closedLoop.render(this.closedLoopAnalysis, design);
    this.drawHarmonic(analysis, design, x, xLabel);
  }

  /** The frequency grid in display units: the last array while the grid and the units are the same. */
  private frequencyAxis(freqHz: number[], units: FrequencyUnit): number[] {
    const last = this.displayedGrid;
    if (last && last.units === units && last.freqHz.length === freqHz.length &&
      last.freqHz.every((f, i) => f === freqHz[i])) return last.x;
    const x = freqHz.map((f) => freqHzToDisplay(f, units));
    this.displayedGrid = { freqHz, units, x };
    return x;
  }

  /** n-th harmonic: the harmonic loop H_n(ω)·P(jnω) when the API sends it, else the controller's HOSIDF. */
  private drawHarmonic(analysis: AnalyzeResponse, design: DesignState, x: number[], xLabel: string): void {
    const n = String(design.harmonicN);
    if (!analysis.results.some((r) => r.hosidf[n] || r.harmonic_loops?.[n])) {
      return; // harmonic n not computed yet: the request for it is on its way
    }
    const withLoops = analysis.results.some((r) => r.harmonic_loops?.[n]);
    const resetResults = analysis.results.filter((r) => !isIdenticallyZero(r.harmonic_loops?.[n] ?? r.hosidf[n]));
    const harmonicCurves = resetResults.map((result): CurveSpec => {
      const index = analysis.results.indexOf(result);
      const style = this.curveStyle(result.id, index);
      const series = (withLoops ? result.harmonic_loops?.[n] : result.hosidf[n])!;
      return { id: result.id, label: style.name, colour: style.colour, dash: style.dash,
        values: magnitudeDbOf(series), show: design.visible[result.id] ?? true };
    });
    setText(this.charts.harmonic.card.querySelector("h3")!, withLoops
      ? `Harmonic n = ${n}: |H${n}(ω)·P(j${n}ω)| of the reset controllers`
      : `Harmonic n = ${n}: HOSIDF |H${n}(ω)| of the reset controllers`);
    this.charts.harmonic.render(x, harmonicCurves, xLabel);
  }

  private updateTimeMessages(design: DesignState): void {
    const allowed = plantSupportsTimeDomain(design.plant);
    const message = allowed ? null
      : "Time-domain plots are off: a measured FRF has no time-domain model to simulate. " +
        "Use the stage model or a custom transfer function for step and vibration responses.";
    for (const chart of [this.charts.step, this.charts.sine, this.charts.cpsd]) chart.setMessage(message);
    if (!allowed) {
      for (const name of ["step", "sine", "noise"] as const) {
        this.timeChannels[name].cancel();
        this.lastRequestKey.delete(name);
        this.setIssues(name, []);
      }
      this.simulations = {};
      this.charts.step.clear();
      this.charts.sine.clear();
      this.charts.cpsd.clear();
      this.timeMetrics.render({}, design);
    }
  }

  private drawTime(name: TimeChannelName): void {
    const response = this.simulations[name];
    const design = this.store.state;
    if (!response || !plantSupportsTimeDomain(design.plant)) return;
    const results = response.results;
    const chart = this.timeChart(name);
    const styled = (result: SimulationResult, index: number) => {
      const style = this.curveStyle(result.id, index);
      return { id: result.id, label: result.stable ? style.name : `${style.name} (unstable)`, colour: style.colour,
        dash: style.dash, show: design.visible[result.id] ?? true };
    };
    // Each controller has its own sample times (min/max decimation); uPlot.join aligns them on one x.
    const tables = results.map((result): uPlot.AlignedData => {
      if (name === "noise") {
        const psd = result.cumulative_psd ?? { freq_hz: [], value: [] };
        const keep = psd.freq_hz.flatMap((f, i) => (f > 0 ? [i] : [])); // log axis: drop DC
        if (keep.length === 0) return [[1], [null]];
        return [keep.map((i) => freqHzToDisplay(psd.freq_hz[i], design.units)),
          keep.map((i) => (result.stable ? psd.value[i] : null))];
      }
      const timeS = result.t_s;
      if (timeS.length === 0) return [[0], [null]];
      const signal = (name === "step" ? result.y : result.e) ?? timeS.map(() => null);
      return [timeS, result.stable ? signal : timeS.map(() => null)];
    });
    const joined = uPlot.join(tables);
    const curves = results.map((result, index): CurveSpec => ({ ...styled(result, index),
      values: joined[index + 1] as CurveSpec["values"] }));
    const xLabel = name === "noise" ? `frequency (${unitLabel(design.units)})` : "time (s)";
    if (name === "sine") {
      chart.card.querySelector("h3")!.textContent =
        `Error e, ${design.scenario.sineFreqHz} Hz sine ${design.scenario.target} (${design.scenario.target === "reference" ? "µm" : "V"} amplitude ${design.scenario.sineAmplitude})`;
    }
    chart.render(joined[0] as number[], curves, xLabel);
    this.timeMetrics.render({ step: this.simulations.step?.results, sine: this.simulations.sine?.results,
      noise: this.simulations.noise?.results }, design);
  }
}

function describeApiError(error: unknown): string {
  if (error instanceof ApiError) return error.issues.map((issue) => issue.msg).join("; ") || error.message;
  return error instanceof TypeError ? `cannot reach the ResetLab server (${error.message})` : String(error);
}

async function boot(): Promise<void> {
  const root = document.getElementById("app")!;
  const status = el("div", { class: "boot", role: "status" }, "Loading presets from the ResetLab server…");
  root.replaceChildren(status);
  live.onAnswer = (answer) => pushBounded(trace.live, { ...answer, t: performance.now() });
  live.connect(); // early, so that the first drag finds it open
  try {
    const presets = await api.presets();
    new App(presets, root);
    document.body.dataset.ready = "true";
  } catch (error) {
    const retry = el("button", { type: "button" }, "retry");
    retry.addEventListener("click", () => void boot());
    const message = error instanceof ApiError ? error.message : `cannot reach the ResetLab server (${String(error)})`;
    status.replaceChildren(el("p", { class: "banner error", role: "alert" }, `Could not load /api/presets: ${message}`), retry);
  }
}

void boot();
