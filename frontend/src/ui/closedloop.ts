// The closed-loop plot for a reference or a plant-input disturbance: the simulated error peak of the sampled loop
// (solid, from the session's sweeps, with the bands where it does not reset twice per period shaded), the HOSIDF
// pseudo-sensitivity S∞ (dashed) and the DF prediction (dotted); and a trust check against simulation at chosen
// frequencies: markers over the curves and a table with the deviation in dB.

import uPlot from "uplot";
import { describeError } from "../api";
import {
  checkRows, closedLoopOf, dfErrorCurve, DEFAULT_CHECK_FREQS_HZ, formatFrequencyList, isResetResult,
  largestDifference, parseFrequencyList, pseudoSensitivityCurve, worstDeviation,
} from "../closedloop";
import type { ControllerStyle } from "../controllers";
import { displayToFreqHz, formatNumber, freqHzToDisplay, unitLabel } from "../numeric";
import type { DesignState } from "../state";
import type { AnalyzeResponse, ClosedLoopCheckPoint, ClosedLoopCheckResponse, ScenarioTarget } from "../types";
import type { SweepProgress } from "../session/sweeps";
import { LineChart, type CurveSpec } from "./charts";
import { el, setAttr, setHidden, setText, uniqueId } from "./dom";
import {
  drawSimulated, faded, renderBandLegend, renderHover, simulatedSeries, type SimulatedSeries,
} from "./simulated";

/** Suffix of the DF curve's series id: `<controller>~df`. */
export const DF_SUFFIX = "~df";

export interface CheckRun {
  response: ClosedLoopCheckResponse;
  target: ScenarioTarget;
  /** The design the check describes (see ClosedLoopPanel.setDesignKey). */
  key: string;
}

export interface ClosedLoopPanelOptions {
  curveStyle: (id: string, index: number) => ControllerStyle;
  onToggle: (id: string, show: boolean) => void;
  /** Run the check at `freqHz` for the current design; resolves with the answer and the design's key. */
  runCheck: (freqHz: number[], target: ScenarioTarget, signal: AbortSignal) => Promise<CheckRun>;
  onBusy: (busy: boolean) => void;
  /** The simulated closed-loop curves (session/sweeps): the points per controller, for the target shown. */
  simulated: { points(id: string): ClosedLoopCheckPoint[]; setTarget(target: ScenarioTarget): void };
}

const TITLES: Record<ScenarioTarget, string> = {
  reference: "Simulated vs pseudo-sensitivity S∞ (HOSIDF) vs DF sensitivity |1/(1+L)|",
  disturbance: "Plant-input disturbance: simulated vs S∞ (HOSIDF) vs DF |P/(1+L)|",
};

export class ClosedLoopPanel {
  readonly container: HTMLElement;
  readonly chart: LineChart;
  private readonly targetSelect: HTMLSelectElement;
  private readonly caption: HTMLElement;
  private readonly gapLine: HTMLElement;
  private readonly bandLegend: HTMLElement;
  private readonly hover: HTMLElement;
  private readonly simulatedStatus: HTMLElement;
  private simulated: SimulatedSeries[] = [];
  private hoverFreqHz: number | null = null;
  private readonly freqInput: HTMLInputElement;
  private readonly checkButton: HTMLButtonElement;
  private readonly status: HTMLElement;
  private readonly error: HTMLElement;
  private readonly table: HTMLTableElement;
  private target: ScenarioTarget = "reference";
  private analysis: AnalyzeResponse | null = null;
  private design: DesignState | null = null;
  private designKey = "";
  private check: CheckRun | null = null;
  private abort: AbortController | null = null;

  constructor(parent: HTMLElement, private readonly options: ClosedLoopPanelOptions) {
    // a full row of the chart grid: the plot with its read-outs on the left, the notes, check and table beside it
    // (under it when the row is too narrow for both)
    this.container = el("div", { class: "closed-loop", "data-plot": "pseudo_sensitivity" });
    const plotColumn = el("div", { class: "closed-loop-plot" });
    const sideColumn = el("div", { class: "closed-loop-side" });
    this.container.append(plotColumn, sideColumn);
    parent.append(this.container);
    this.chart = new LineChart(plotColumn, {
      key: "pseudo-sensitivity", title: TITLES.reference, yLabel: "error peak (dB)", logX: true, heightPx: 260,
      syncKey: "frequency", yClampMin: -150, yClampMax: 60,
      onToggle: (id, show) => options.onToggle(id.endsWith(DF_SUFFIX) ? id.slice(0, -DF_SUFFIX.length) : id, show),
    });
    this.chart.drawHooks.push((u) => {
      if (this.design) drawSimulated(u, this.simulated, this.design.units);
      this.drawMarkers(u);
    });
    this.chart.onBuild = (u) => {
      u.over.addEventListener("mousemove", (event) => {
        const value = u.posToVal(event.offsetX, "x");
        this.showHover(this.design && Number.isFinite(value) ? displayToFreqHz(value, this.design.units) : null);
      });
      u.over.addEventListener("mouseleave", () => this.showHover(null));
    };

    this.targetSelect = el("select", { class: "small", "aria-label": "closed-loop input", "data-closed-loop-target": "" },
      el("option", { value: "reference" }, "reference r"),
      el("option", { value: "disturbance" }, "disturbance d (plant input)"));
    this.targetSelect.addEventListener("change", () => {
      this.target = this.targetSelect.value as ScenarioTarget;
      this.options.simulated.setTarget(this.target);
      this.draw();
      this.drawTable();
    });
    const title = this.chart.card.querySelector(".chart-title")!;
    title.insertBefore(this.targetSelect, title.querySelector("[data-export-png]"));

    this.caption = el("p", { class: "chart-caption", "data-closed-loop-assumption": "" });
    this.gapLine = el("p", { class: "chart-caption", "data-closed-loop-gap": "" });
    this.bandLegend = el("p", { class: "chart-caption reset-bands", "data-reset-bands": "" });
    this.hover = el("p", { class: "chart-caption closed-loop-hover", "data-closed-loop-hover": "", "aria-live": "off" });
    this.simulatedStatus = el("p", { class: "chart-caption", role: "status", "data-simulated-status": "" });

    const inputId = uniqueId("check-freqs");
    this.freqInput = el("input", { type: "text", id: inputId, "data-check-input": "freq_hz", spellcheck: "false",
      value: formatFrequencyList(DEFAULT_CHECK_FREQS_HZ), title: "frequencies of the check, Hz (comma separated)" });
    this.freqInput.addEventListener("keydown", (event) => {
      if (event.key === "Enter" && !this.abort) void this.start();
    });
    this.checkButton = el("button", { type: "button", "data-action": "closed-loop-check",
      title: "Simulate a unit sine at each frequency for the visible reset controllers and compare the error peak with S∞" },
      "check against simulation");
    this.checkButton.addEventListener("click", () => (this.abort ? this.abort.abort() : void this.start()));
    this.status = el("span", { class: "hint", role: "status", "data-check-status": "" });
    this.error = el("div", { class: "param-error", role: "alert", "data-error-for": "closed-loop-check", hidden: true });
    this.table = el("table", { class: "data-table check-table", "data-table": "closed-loop-check", hidden: true });
    plotColumn.append(this.simulatedStatus, this.hover, this.bandLegend);
    sideColumn.append(this.caption, this.gapLine,
      el("div", { class: "row-buttons check-controls" },
        el("label", { for: inputId }, "check at (Hz)"), this.freqInput, this.checkButton, this.status),
      this.error, el("div", { class: "table-host" }, this.table));
  }

  setBusy(busy: boolean): void {
    this.chart.setBusy(busy);
  }

  /** Identity of the current design (plant and parameters): a check of another design is stale. */
  setDesignKey(key: string): void {
    if (key === this.designKey) return;
    this.designKey = key;
    if (this.check) {
      this.drawTable();
      this.chart.uplot?.redraw(false, false);
    }
  }

  render(analysis: AnalyzeResponse, design: DesignState): void {
    // During a drag the plot keeps the last committed analysis: nothing it shows changed, skip the redraw.
    const unchanged = analysis === this.analysis && design.visible === this.design?.visible &&
      design.units === this.design?.units;
    this.analysis = analysis;
    this.design = design;
    if (unchanged) return;
    this.draw();
    if (this.check) this.drawTable(); // visibility may have changed
  }

  private draw(): void {
    const analysis = this.analysis;
    const design = this.design;
    if (!analysis || !design) return;
    const target = this.target;
    setText(this.chart.card.querySelector("h3")!, TITLES[target]);
    const withClosedLoop = analysis.results.filter((r) => closedLoopOf(r, target));
    if (withClosedLoop.length === 0) {
      this.chart.clear();
      this.chart.setMessage("This server's /api/analyze sends no closed-loop harmonics (closed_loop) yet.");
      setText(this.caption, "");
      setText(this.gapLine, "");
      return;
    }
    this.chart.setMessage(null);
    const x = analysis.freq_hz.map((f) => freqHzToDisplay(f, design.units));
    const curves: CurveSpec[] = [];
    const gaps: string[] = [];
    analysis.results.forEach((result, index) => {
      const closed = closedLoopOf(result, target);
      if (!closed) return;
      const style = this.options.curveStyle(result.id, index);
      const show = design.visible[result.id] ?? true;
      const pseudo = pseudoSensitivityCurve(closed);
      const df = dfErrorCurve(result, target) ?? pseudo.map(() => null);
      curves.push({ id: result.id, label: style.name, colour: style.colour, dash: [6, 3], values: pseudo, show });
      curves.push({ id: result.id + DF_SUFFIX, label: `${style.name} DF`, colour: faded(style.colour),
        dash: [1, 3], values: df, show, legend: false });
      const gap = show && isResetResult(result) ? largestDifference(pseudo, df) : null;
      if (gap && Math.abs(gap.db) >= 0.1) {
        gaps.push(`${style.name} ${gap.db > 0 ? "+" : ""}${formatNumber(gap.db, 3)} dB at ` +
          `${formatNumber(x[gap.index], 3)} ${unitLabel(design.units)}`);
      }
    });
    this.chart.render(x, curves, `frequency (${unitLabel(design.units)})`);
    const assumption = withClosedLoop.map((r) => closedLoopOf(r, target)!.assumption).find(Boolean) ?? "";
    setText(this.caption, "Solid: the simulated error peak (the sampled loop in periodic steady state, 1 Hz–1 kHz, " +
      "computed after each change); dashed: the HOSIDF prediction S∞, peak of the closed-loop error with its higher " +
      "harmonics; dotted: the DF prediction |E₁|; markers: a check against simulation (ring predicted, dot " +
      "simulated)." + (assumption ? ` Assumption: ${assumption}.` : ""));
    setAttr(this.caption, "title", assumption);
    setText(this.gapLine, gaps.length ? `Largest S∞ − DF: ${gaps.join(" · ")}` : "");
    this.refreshSimulated();
  }

  /** The session has new simulated points (or another design): redraw the simulated curves over the plot. */
  simulatedUpdated(): void {
    if (!this.analysis || !this.design) return;
    this.refreshSimulated();
    this.chart.uplot?.redraw(false, false);
  }

  /** How far the session's sweep of the shown controllers has come. */
  simulatedProgress(progress: SweepProgress): void {
    this.chart.card.toggleAttribute("data-simulating", progress.running);
    setText(this.simulatedStatus, progress.running
      ? `simulating ${progress.done}/${progress.total} points…`
      : progress.total > 0 && progress.done < progress.total ? `simulated ${progress.done}/${progress.total} points` : "");
  }

  private refreshSimulated(): void {
    const analysis = this.analysis;
    const design = this.design;
    if (!analysis || !design) return;
    this.simulated = analysis.results.flatMap((result, index) => {
      if (!(design.visible[result.id] ?? true) || !closedLoopOf(result, this.target)) return [];
      const points = this.options.simulated.points(result.id);
      if (points.length === 0) return [];
      const style = this.options.curveStyle(result.id, index);
      return [simulatedSeries(result.id, style.name, style.colour, points)];
    });
    setAttr(this.chart.card, "data-simulated-shown", this.simulated.map((s) => s.id).join(","));
    setAttr(this.chart.card, "data-simulated-target", this.target);
    renderBandLegend(this.bandLegend, this.simulated);
    this.showHover(this.hoverFreqHz);
  }

  private showHover(freqHz: number | null): void {
    this.hoverFreqHz = freqHz;
    if (this.design) renderHover(this.hover, this.simulated, freqHz, this.design.units);
  }

  private stale(): boolean {
    return this.check !== null && this.check.key !== this.designKey;
  }

  private async start(): Promise<void> {
    const parsed = parseFrequencyList(this.freqInput.value);
    if ("error" in parsed) {
      this.showError(parsed.error);
      this.freqInput.setAttribute("aria-invalid", "true");
      return;
    }
    this.freqInput.removeAttribute("aria-invalid");
    this.showError(null);
    const abort = new AbortController();
    this.abort = abort;
    const target = this.target;
    setText(this.checkButton, "cancel check");
    this.container.setAttribute("data-busy", "");
    this.options.onBusy(true);
    const started = performance.now();
    const tick = () => {
      this.status.textContent = `simulating ${parsed.values.length} frequencies (${target})… ` +
        `${((performance.now() - started) / 1000).toFixed(0)} s`;
    };
    tick();
    const timer = setInterval(tick, 250);
    try {
      this.check = await this.options.runCheck(parsed.values, target, abort.signal);
      if (this.target !== this.check.target) {
        this.target = this.check.target;
        this.targetSelect.value = this.target;
        this.draw();
      }
      setText(this.status, `checked in ${((performance.now() - started) / 1000).toFixed(1)} s`);
      this.drawTable();
      this.chart.uplot?.redraw(false, false);
    } catch (error) {
      const aborted = error instanceof DOMException && error.name === "AbortError";
      setText(this.status, aborted ? "check cancelled" : "");
      if (!aborted) this.showError(describeError(error));
    } finally {
      clearInterval(timer);
      this.abort = null;
      setText(this.checkButton, "check against simulation");
      this.container.removeAttribute("data-busy");
      this.options.onBusy(false);
    }
  }

  private showError(message: string | null): void {
    setHidden(this.error, message === null);
    setText(this.error, message ?? "");
  }

  private drawTable(): void {
    const check = this.check;
    if (!check) {
      setHidden(this.table, true);
      return;
    }
    const design = this.design;
    const response = check.response;
    const head = el("thead", {}, el("tr", {}, ...[
      ["controller", ""], ["f (Hz)", ""], ["S∞ predicted (dB)", "HOSIDF pseudo-sensitivity at this frequency"],
      ["simulated peak (dB)", "steady-state peak |e| of the simulated loop"],
      ["deviation (dB)", "simulated − predicted"], ["resets / period", "counted in the simulation"], ["", ""],
    ].map(([text, title]) => el("th", { scope: "col", title: title || null }, text))));
    const body = el("tbody");
    const worst = worstDeviation(response);
    for (const row of checkRows(response)) {
      const { point } = row;
      const index = this.analysis?.results.findIndex((r) => r.id === row.id) ?? 0;
      const style = this.options.curveStyle(row.id, Math.max(index, 0));
      const swatch = el("span", { class: "swatch", "aria-hidden": "true" });
      swatch.style.background = style.colour;
      const deviation = point.deviation_db;
      const tr = el("tr", { "data-check-controller": row.id, "data-freq": String(point.freq_hz),
        "data-resets-as-assumed": String(point.resets_as_assumed) },
        el("th", { scope: "row" }, swatch, row.name || style.name),
        el("td", {}, formatNumber(point.freq_hz, 4)),
        el("td", { "data-metric": "predicted_peak_db" }, formatNumber(point.predicted_peak_db, 4)),
        el("td", { "data-metric": "simulated_peak_db" }, formatNumber(point.simulated_peak_db, 4)),
        el("td", { "data-metric": "deviation_db", class: deviation !== null && Math.abs(deviation) >= 1 ? "deviation" : null },
          deviation === null || !Number.isFinite(deviation) ? "—" : `${deviation > 0 ? "+" : ""}${formatNumber(deviation, 3)}`),
        el("td", { "data-metric": "resets_per_period" }, formatNumber(point.resets_per_period, 3)),
        el("td", { "data-metric": "flag", class: row.flag ? "warning" : null }, row.flag ?? "✓"));
      if (design && !(design.visible[row.id] ?? true)) tr.setAttribute("data-hidden", "");
      body.append(tr);
    }
    const summary = [...worst].map(([id, db]) => {
      const name = response.results.find((r) => r.id === id)?.name ?? id;
      return `${name} ${db === null ? "—" : `≤ ${formatNumber(db, 2)} dB`}`;
    }).join(" · ");
    const notes = [`${check.target === "reference" ? "unit sine reference" : "unit sine disturbance at the plant input"}, ` +
      `harmonics up to 9; largest |deviation|: ${summary}`];
    if (this.stale()) notes.push("the design changed since this check: run it again");
    if (check.target !== this.target) notes.push(`this check is for the ${check.target}; the plot shows the ${this.target}`);
    this.table.replaceChildren(
      el("caption", {}, "Trust check: simulated error peak vs S∞", el("div", { class: "hint" }, notes.join(". "))),
      head, body);
    setHidden(this.table, false);
    this.table.toggleAttribute("data-stale", this.stale());
  }

  /** Simulated peaks (filled) and the check's predictions (rings) at the checked frequencies. */
  private drawMarkers(u: uPlot): void {
    const check = this.check;
    const design = this.design;
    if (!check || !design || this.stale() || check.target !== this.target) return;
    const ctx = u.ctx;
    const ratio = uPlot.pxRatio;
    ctx.save();
    ctx.beginPath();
    ctx.rect(u.bbox.left, u.bbox.top, u.bbox.width, u.bbox.height);
    ctx.clip();
    check.response.results.forEach((result) => {
      if (!(design.visible[result.id] ?? true)) return;
      const index = this.analysis?.results.findIndex((r) => r.id === result.id) ?? 0;
      const colour = this.options.curveStyle(result.id, Math.max(index, 0)).colour;
      for (const point of result.points) {
        const x = u.valToPos(freqHzToDisplay(point.freq_hz, design.units), "x", true);
        const yOf = (db: number | null) => (db === null || !Number.isFinite(db) ? null : u.valToPos(db, "y", true));
        const ySim = yOf(point.simulated_peak_db);
        const yPred = yOf(point.predicted_peak_db);
        ctx.lineWidth = 1.5 * ratio;
        if (yPred !== null) {
          ctx.strokeStyle = colour;
          ctx.beginPath();
          ctx.arc(x, yPred, 5 * ratio, 0, 2 * Math.PI);
          ctx.stroke();
        }
        if (ySim !== null) {
          if (yPred !== null) {
            ctx.beginPath();
            ctx.moveTo(x, yPred);
            ctx.lineTo(x, ySim);
            ctx.stroke();
          }
          ctx.fillStyle = colour;
          ctx.beginPath();
          ctx.arc(x, ySim, 3.5 * ratio, 0, 2 * Math.PI);
          ctx.fill();
          if (!point.resets_as_assumed || !point.stable) {
            ctx.strokeStyle = "#d00";
            ctx.lineWidth = 2 * ratio;
            ctx.beginPath();
            ctx.arc(x, ySim, 8 * ratio, 0, 2 * Math.PI);
            ctx.stroke();
          }
        }
      }
    });
    ctx.restore();
  }
}
