// ResetLab browser tuning session: one store → session (latest-wins request channels, caches) → uPlot charts and
// tables. This module only wires the parts together.

import "uplot/dist/uPlot.min.css";
import "./style.css";
import { api, ApiError, issueTarget, live, unreachable } from "./api";
import { frequencyCurvesCsv } from "./export";
import {
  designCglpRequest, designKey, designTriggerRequest, exportRequest, plantKey, sweepRequest, tableRequest,
  TIME_CHANNELS, trustCheckRequest, tuneRequest, vizRequest,
} from "./session/requests";
import { Session, type ChannelName } from "./session/session";
import {
  defaultDesign, designFromFile, designToFile, FRF_NO_TIME_MODEL, plantSupportsTimeDomain, specFromPresets,
  USE_A_MODEL, type DesignState,
} from "./state";
import { DesignStore, type Change } from "./store";
import { installTrace, timed, trace, traceChange, traceDraw, traceLive, traceSweep } from "./trace";
import type { PresetsResponse } from "./types";
import { BusyIndicator } from "./ui/busy";
import { ClosedLoopPanel } from "./ui/closedloop";
import { ExportPanel } from "./ui/codeexport";
import { DesignHelper } from "./ui/design";
import { download, el, setHidden, setProp, setText } from "./ui/dom";
import { Drawing, frequencyCharts, type Charts } from "./ui/drawing";
import { BodeHandles } from "./ui/handles";
import { BodePanel } from "./ui/margins";
import { HashSync } from "./ui/hashsync";
import { IssueBoard } from "./ui/issues";
import { buildCharts, buildLayout, type Layout } from "./ui/layout";
import { ControllerToggles, PlantPanel } from "./ui/panels";
import { ParamPanel } from "./ui/params";
import { ScenarioPanel } from "./ui/scenario";
import { Stage3dPanel } from "./ui/stage3d";
import { MarginsTable, TimeMetricsTable, VibrationTable } from "./ui/tables";
import { timeChart, TimePlots } from "./ui/timeplots";
import { cancelTuneJob, TunePanel } from "./ui/tune";
import { resetControllerIds, setResetControllers } from "./trigger";
import { TriggerPanel } from "./ui/trigger";
import { DesignMapPanel } from "./ui/designmap";

class App {
  private readonly store: DesignStore;
  private readonly layout: Layout;
  private readonly charts: Charts;
  private readonly params: ParamPanel;
  private readonly toggles: ControllerToggles;
  private readonly plantPanel: PlantPanel;
  private readonly scenarioPanel: ScenarioPanel;
  private readonly closedLoop: ClosedLoopPanel;
  private readonly designHelper: DesignHelper;
  private readonly triggerPanel: TriggerPanel;
  private readonly vibration: VibrationTable;
  private readonly tunePanel: TunePanel;
  private readonly designMap: DesignMapPanel;
  private readonly drawing: Drawing;
  private readonly timePlots: TimePlots;
  private readonly busy: BusyIndicator;
  private readonly issues: IssueBoard<ChannelName>;
  private readonly hash: HashSync;
  private readonly session: Session;

  constructor(private readonly presets: PresetsResponse, root: HTMLElement) {
    setResetControllers(resetControllerIds(presets.controllers));
    const spec = specFromPresets(presets);
    const defaults = defaultDesign(spec);
    this.hash = new HashSync(defaults, spec);
    const decoded = this.hash.read();
    const store = this.store = new DesignStore(decoded.design);
    const controllers = presets.controllers;
    const ids = controllers.map((controller) => controller.id);

    const layout = this.layout = buildLayout(root, {
      units: (units) => store.update({ units }),
      harmonic: (harmonicN) => store.update({ harmonicN }),
      defaults: () => {
        this.params.clearLocalErrors();
        store.update({ params: { ...defaults.params } });
      },
      copyLink: () => this.copyLink(),
      save: () => download("resetlab-design.json", designToFile(store.state), "application/json"),
      load: async (file) => {
        const { design, problems } = designFromFile(await file.text(), defaults, spec);
        this.params.clearLocalErrors();
        this.scenarioPanel.clearLocalErrors();
        store.update(design);
        this.showNotice(problems.length ? `Loaded ${file.name} with problems: ${problems.join("; ")}` : `Loaded ${file.name}`);
      },
      exportCsv: () => this.exportCsv(),
    });
    const { sections, hosts } = layout;
    this.params = new ParamPanel(sections.params, spec, store);
    this.toggles = new ControllerToggles(sections.controllers, controllers, store);
    this.plantPanel = new PlantPanel(sections.plant, store, presets.plants);
    this.scenarioPanel = new ScenarioPanel(sections.scenario, store);

    const onToggle = (id: string, shown: boolean) => {
      if (store.state.visible[id] !== shown) store.setVisible(id, shown);
    };
    const bode = new BodePanel(layout.bodeStrip, controllers);
    const charts = this.charts = buildCharts(layout, onToggle, bode.focus);
    bode.attach(charts.magnitude, charts.phase);
    this.triggerPanel = new TriggerPanel(controllers, store, async (id, bandHz, kind, signal) => {
      this.busy.task("trigger", true);
      try {
        return await api.designTrigger(designTriggerRequest(store.state, id, bandHz, kind), signal);
      } finally {
        this.busy.task("trigger", false);
      }
    });
    sections.export.after(this.triggerPanel.section); // last: the panels above keep their places
    new BodeHandles(charts.magnitude, store, spec, [this.triggerPanel.handle()]);
    for (const chart of Object.values(charts)) trace.overlays[chart.options.key] = chart.overlay.counts;

    // the closed loop (pseudo-sensitivity and its check against simulation), next to the DF sensitivity
    this.closedLoop = new ClosedLoopPanel(layout.frequencyGrid, {
      curveStyle: (id, index) => this.drawing.curveStyle(id, index),
      onToggle,
      runCheck: async (freqHz, target, signal) => {
        const key = designKey(store.state);
        const request = trustCheckRequest(ids, store.state, this.session.analysis, freqHz, target);
        return { response: await api.closedLoopCheck(request, signal), target, key };
      },
      onBusy: (busy) => this.busy.task("check", busy),
      simulated: {
        points: (id) => this.session.sweeps?.points(id) ?? [],
        setTarget: (target) => this.session.sweeps?.setTarget(target),
      },
    });
    layout.frequencyGrid.insertBefore(this.closedLoop.container, charts.nyquist.card);
    this.closedLoop.setDesignKey(designKey(store.state));

    this.designHelper = new DesignHelper(sections.design, store, spec, async (targetLeadDeg, solveFor, signal) => {
      const request = designCglpRequest(store.state, targetLeadDeg, solveFor);
      this.busy.task("design", true);
      try {
        const response = await api.designCglp(request, signal);
        return { response, params: request.params, plantKey: JSON.stringify(request.plant) };
      } finally {
        this.busy.task("design", false);
      }
    }, () => plantKey(store.state));

    const margins = new MarginsTable(hosts.margins, controllers);
    const timeMetrics = new TimeMetricsTable(hosts.timeMetrics, controllers);
    this.vibration = new VibrationTable(hosts.vibration, controllers,
      async (signal) => (await api.table(tableRequest(store.state), signal)).cells);

    this.tunePanel = new TunePanel(hosts.tune, store, spec, {
      request: (form) => tuneRequest(store.state, form),
      unavailable: () => plantSupportsTimeDomain(store.state.plant) ? null
        : `tuning simulates the loop: ${FRF_NO_TIME_MODEL} (${USE_A_MODEL})`,
      plantKey: () => plantKey(store.state),
      start: (request, signal) => api.tune(request, signal),
      poll: (jobId, signal) => api.tuneStatus(jobId, signal),
      cancel: (jobId) => cancelTuneJob(jobId),
      onBusy: (busy) => this.busy.task("tune", busy),
    });
    const mapHost = el("div", { class: "table-host" });
    hosts.tune.after(el("h2", {}, "Design map"), mapHost);
    this.designMap = new DesignMapPanel(mapHost, store, spec, presets.controllers, {
      request: (id, grid, metrics, durationS) => sweepRequest(store.state, id, grid, metrics, durationS),
      start: (request, signal) => api.sweep(request, signal),
      poll: (jobId, signal) => api.sweepStatus(jobId, signal),
      cancel: (jobId) => api.cancelSweep(jobId),
      onBusy: (busy) => this.busy.task("sweep", busy),
    });
    new ExportPanel(sections.export, controllers, {
      request: (id, fsHz, name) => exportRequest(store.state, id, fsHz, name),
      run: async (request, signal) => {
        this.busy.task("export", true);
        try {
          return await api.exportController(request, signal);
        } finally {
          this.busy.task("export", false);
        }
      },
      onBusy: () => undefined,
    });
    new Stage3dPanel(hosts.stage, controllers, {
      get: (signal) => api.viz(signal),
      set: (request, signal) => api.setViz(request, signal),
      request: (ids, scenario) => vizRequest(store.state, ids, scenario),
      unavailable: () => plantSupportsTimeDomain(store.state.plant) ? null
        : `the 3D view simulates the loop: ${FRF_NO_TIME_MODEL}`,
      onDesign: (listener) => store.subscribe((_design, change) => {
        if (!change.live && (change.parts.has("params") || change.parts.has("plant") || change.parts.size === 0)) listener();
      }),
    });

    this.drawing = new Drawing(controllers, { charts, margins, closedLoop: this.closedLoop, bode });
    this.timePlots = new TimePlots((id, index) => this.drawing.curveStyle(id, index), { charts, timeMetrics });
    this.busy = new BusyIndicator(layout.busy, [...frequencyCharts(charts), this.closedLoop.chart],
      (name) => timeChart(charts, name), () => this.session.dragging);
    this.issues = new IssueBoard({ params: this.params, plant: this.plantPanel, scenario: this.scenarioPanel,
      banner: layout.banner }, spec, () => store.state);
    this.session = new Session(ids, store, api, {
      analysisReady: (submission) => {
        timed("draw frequency", () => this.drawFrequency());
        traceDraw("analyze", submission);
      },
      simulationReady: (name, submission) => {
        timed(`draw ${name}`, () => this.timePlots.drawTime(name, this.session.simulations, store.state));
        traceDraw(name, submission);
      },
      issues: (channel, issues) => this.issues.set(channel, issues),
      busy: (channel, busy) => this.busy.channel(channel, busy),
      onScreen: (name) => timeChart(charts, name).onScreen,
      timed,
    }, {
      show: (view) => margins.renderStability(view),
      stale: (stale) => margins.setStabilityStale(stale),
      busy: (busy) => this.busy.task("stability", busy),
    }, {
      updated: () => this.closedLoop.simulatedUpdated(),
      progress: (progress) => this.closedLoop.simulatedProgress(progress),
      sent: (step) => traceSweep(step, this.session.dragging),
    });

    store.subscribe((design, change) => timed("change", () => this.onChange(design, change)));
    store.onGrab((param) => timed("grab", () => this.prepareDrag(param)));
    this.hash.listen(({ design, problems }) => {
      this.params.clearLocalErrors();
      this.scenarioPanel.clearLocalErrors();
      store.update(design);
      if (problems.length) this.showNotice(`Link partly ignored: ${problems.join("; ")}`);
    });
    if (decoded.problems.length) this.showNotice(`Link partly ignored: ${decoded.problems.join("; ")}`);
    this.hash.write(store.state);
    this.session.start(store.state, store.revision);
    this.timePlots.updateTimeMessages(store.state);
    this.timePlots.updateCaptions(store.state);
    this.refreshPanels(store.state);
  }

  private onChange(design: DesignState, change: Change): void {
    traceChange(change);
    const parts = change.parts;
    this.session.onChange(design, change);
    if (parts.has("plant")) this.timePlots.updateTimeMessages(design);
    if (parts.has("params") || parts.has("plant")) {
      this.vibration.markStale();
      this.closedLoop.setDesignKey(designKey(design));
    }
    if (parts.has("trigger")) this.closedLoop.setDesignKey(designKey(design)); // the table has no trigger
    if (parts.has("visible") || parts.has("units") || parts.has("harmonicN")) {
      this.drawFrequency();
      for (const name of TIME_CHANNELS) this.timePlots.drawTime(name, this.session.simulations, design);
    }
    if (parts.has("plant")) this.issues.drop((issue) => issueTarget(issue.loc).kind === "plant");
    if (parts.has("scenario")) this.issues.drop((issue) => issueTarget(issue.loc).kind === "scenario");
    if (parts.has("units")) this.issues.show(); // the messages name frequencies in the display unit
    this.refreshPanels(design);
    if (!change.live) {
      this.hash.write(design);
      this.busy.show(); // the end of a drag: only what is still computing stays marked
    }
  }

  /**
   * A slider or handle of `param` was pressed. When it is known which controllers `param` enters, the frequency
   * plots draw their bases without those controllers' curves now, so the drag's first answer is drawn over them.
   */
  private prepareDrag(param: string): void {
    const ids = this.session.changing(param);
    if (!ids) return;
    const changing = new Set(ids);
    for (const chart of frequencyCharts(this.charts)) chart.prepareOverlay(changing);
  }

  private drawFrequency(): void {
    this.drawing.drawFrequency(this.session.analysis, this.session.closedLoopAnalysis, this.store.state);
  }

  private refreshPanels(design: DesignState): void {
    this.params.refresh(design);
    this.designHelper.refresh(design);
    this.triggerPanel.refresh(design);
    this.tunePanel.refresh(design);
    this.designMap.refresh(design);
    this.toggles.refresh(design);
    this.plantPanel.refresh(design);
    this.scenarioPanel.refresh(design);
    document.querySelectorAll<HTMLInputElement>("[data-units]").forEach((radio) => {
      setProp(radio, "checked", radio.value === design.units);
    });
    const harmonic = document.querySelector<HTMLSelectElement>("[data-harmonic]");
    if (harmonic) setProp(harmonic, "value", String(design.harmonicN));
  }

  private showNotice(text: string): void {
    setHidden(this.layout.notice, false);
    setText(this.layout.notice, text);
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
    const analysis = this.session.analysis;
    if (!analysis) return this.showNotice("Nothing to export yet.");
    const design = this.store.state;
    const ids = this.presets.controllers.map((c) => c.id).filter((id) => design.visible[id]);
    download("resetlab-curves.csv", frequencyCurvesCsv(analysis, ids), "text/csv");
  }
}

async function boot(): Promise<void> {
  const root = document.getElementById("app")!;
  const status = el("div", { class: "boot", role: "status" }, "Loading presets from the ResetLab server…");
  root.replaceChildren(status);
  live.onAnswer = traceLive;
  live.connect(); // early, so that the first drag finds it open
  try {
    const presets = await api.presets();
    new App(presets, root);
    document.body.dataset.ready = "true";
  } catch (error) {
    const retry = el("button", { type: "button" }, "retry");
    retry.addEventListener("click", () => void boot());
    const message = error instanceof ApiError ? error.message : unreachable(String(error));
    status.replaceChildren(el("p", { class: "banner error", role: "alert" }, `Could not load /api/presets: ${message}`), retry);
  }
}

installTrace();
void boot();
