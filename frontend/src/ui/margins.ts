// Margins where the eye is: the strip above the Bode plots (the view's range, reset zoom, pin/unpin a reference
// ghost, how to zoom and solo; per shown controller its crossover, PM, GM and peak |S|, from every drawn answer,
// live ones included) and the crossover, PM and GM markers on the Bode plots in each controller's colour.

import uPlot from "uplot";
import "./bode.css";
import { controllerStyle } from "../controllers";
import {
  defaultFocusHz, definedSpanHz, keepFocus, LIVE_METRICS, liveMetricTexts, loopMetrics, type LiveMetric,
  type LoopMetrics,
} from "../loopmetrics";
import { formatNumber, freqHzToDisplay, unitLabel } from "../numeric";
import type { DesignState } from "../state";
import type { AnalyzeResponse, PresetController } from "../types";
import type { LineChart } from "./charts";
import { el, setAttr, setHidden, setText } from "./dom";
import { FrequencyFocus, withPlotClip } from "./focus";

/** One controller's markers: its colour and its margins as drawn. */
interface Marked {
  id: string;
  colour: string;
  metrics: LoopMetrics;
}

export const ZOOM_HINT = "Drag across a plot to zoom in, double-click or “reset zoom” to go back. Click a name in a " +
  "legend to solo that controller (the others dimmed; again to un-solo), its colour box to hide or show it.";

/** The strip, the focus controls and the Bode markers, for the frequency plots of one page. */
export class BodePanel {
  readonly focus = new FrequencyFocus();
  private readonly cells = new Map<string, { column: HTMLElement[]; metric: Record<LiveMetric, HTMLElement> }>();
  private readonly rangeText: HTMLElement;
  private readonly resetButton: HTMLButtonElement;
  private readonly pinButton: HTMLButtonElement;
  private readonly unpinButton: HTMLButtonElement;
  private readonly ghostText: HTMLElement;
  private readonly crossoverHeader: HTMLElement;
  private marked: Marked[] = [];
  /** The margins of a result, kept per loop (a drag's answers keep the loops of the controllers they leave). */
  private readonly metrics = new WeakMap<object, LoopMetrics>();
  private units: DesignState["units"] = "hz";

  constructor(parent: HTMLElement, controllers: PresetController[]) {
    const button = (action: string, text: string, title: string, onClick: () => void) => {
      const b = el("button", { type: "button", class: "small", "data-action": action, title }, text);
      b.addEventListener("click", onClick);
      return b;
    };
    this.rangeText = el("span", { class: "focus-range", "data-focus-range": "" }, "");
    this.resetButton = button("reset-zoom", "reset zoom", "Show the default range around the crossovers again",
      () => this.focus.resetZoom());
    const allButton = button("full-range", "full range", "Show the whole analysed grid", () => this.focus.showAll());
    this.pinButton = button("pin-ghost", "pin as reference", "Keep the curves shown now as a grey dashed ghost on " +
      "the frequency plots, to compare against while tuning", () => this.focus.pin());
    this.unpinButton = button("unpin-ghost", "unpin", "Remove the reference ghost", () => this.focus.unpin());
    this.ghostText = el("span", { class: "focus-ghost", "data-ghost-status": "" }, "");
    const bar = el("div", { class: "focus-bar" }, this.rangeText, this.resetButton, allButton, this.pinButton, this.unpinButton,
      this.ghostText, el("span", { class: "chart-hint", "data-zoom-hint": "" }, ZOOM_HINT));

    this.crossoverHeader = el("th", { scope: "row" }, "crossover");
    const head = el("tr", {}, el("th", { scope: "col" }, "DF margins, live"));
    const rows: Record<LiveMetric, HTMLTableRowElement> = {
      crossover: el("tr", {}, this.crossoverHeader),
      pm: el("tr", {}, el("th", { scope: "row", title: "phase margin at the first gain crossover" }, "PM")),
      gm: el("tr", {}, el("th", { scope: "row", title: "smallest upward gain margin (∞: no phase crossover)" }, "GM")),
      peak_s: el("tr", {}, el("th", { scope: "row", title: "peak of |1/(1+L)|" }, "peak |S|")),
    };
    controllers.forEach((controller, index) => {
      const style = controllerStyle(controller.id, index, controller.name);
      const swatch = el("span", { class: "swatch", "aria-hidden": "true" });
      swatch.style.background = style.colour;
      const th = el("th", { scope: "col", "data-controller": controller.id }, swatch, style.name);
      head.append(th);
      const metric = {} as Record<LiveMetric, HTMLElement>;
      for (const name of LIVE_METRICS) {
        metric[name] = el("td", { "data-live-metric": name, "data-controller": controller.id }, "—");
        rows[name].append(metric[name]);
      }
      this.cells.set(controller.id, { column: [th, ...LIVE_METRICS.map((name) => metric[name])], metric });
    });
    const table = el("table", { class: "margins-strip", "data-table": "live-margins",
      title: "Read off the plotted curves at every step of a drag; the margins table below has the refined values" },
    el("thead", {}, head), el("tbody", {}, ...LIVE_METRICS.map((name) => rows[name])));
    parent.append(bar, el("div", { class: "margins-strip-host" }, table));
    this.focus.onChange = () => this.refreshBar();
    this.refreshBar();
  }

  /** Draw the PM markers on the phase plot and the crossover and GM markers on the magnitude plot. */
  attach(magnitude: LineChart, phase: LineChart): void {
    magnitude.annotationHooks.push((u, ratio) => this.drawMagnitudeMarkers(u, ratio));
    phase.annotationHooks.push((u, ratio) => this.drawPhaseMarkers(u, ratio));
  }

  /**
   * Before the frequency plots draw `analysis`: the margins of every controller (the strip's texts, written in
   * place), the markers' data, the units of the x values and the default range.
   */
  update(analysis: AnalyzeResponse, design: DesignState): void {
    const unitsChanged = this.units !== design.units;
    this.units = design.units;
    this.focus.units = design.units;
    if (unitsChanged) this.refreshBar();
    const marked: Marked[] = [];
    analysis.results.forEach((result, index) => {
      const id = result.id ?? "";
      const cells = this.cells.get(id);
      const shown = design.visible[id] ?? true;
      let metrics = this.metrics.get(result.loop);
      if (!metrics) {
        metrics = loopMetrics(analysis.freq_hz, result);
        this.metrics.set(result.loop, metrics);
      }
      if (shown) marked.push({ id, colour: controllerStyle(id, index).colour, metrics });
      if (!cells) return;
      for (const element of cells.column) setHidden(element, !shown);
      const texts = liveMetricTexts(metrics, design.units);
      for (const name of LIVE_METRICS) setText(cells.metric[name], texts[name]);
      setAttr(cells.metric.pm, "data-sign", metrics.pmDeg === null ? "none" : metrics.pmDeg > 0 ? "positive" : "negative");
    });
    for (const [id, cells] of this.cells) {
      if (!analysis.results.some((r) => r.id === id)) {
        for (const element of cells.column) setHidden(element, true);
      }
    }
    this.marked = marked;
    const grid: [number, number] = [analysis.freq_hz[0], analysis.freq_hz[analysis.freq_hz.length - 1]];
    const measured = design.plant.kind === "frd";
    const span = measured && analysis.results[0]
      ? definedSpanHz(analysis.freq_hz, analysis.results[0].loop.re) ?? grid : grid;
    const crossovers = marked.map((m) => m.metrics.crossoverHz);
    this.focus.setDefault(measured ? span
      : keepFocus(this.focus.defaultRangeHz, defaultFocusHz(crossovers, span), crossovers));
  }

  private refreshBar(): void {
    const range = this.focus.rangeHz();
    const units = this.units;
    setText(this.rangeText, range
      ? `${this.focus.zoomed ? "zoomed" : "showing"} ${formatNumber(freqHzToDisplay(range[0], units), 3)} – ` +
        `${formatNumber(freqHzToDisplay(range[1], units), 3)} ${unitLabel(units)}`
      : "");
    this.resetButton.disabled = !this.focus.zoomed;
    const ghost = this.focus.ghostIds;
    this.unpinButton.disabled = ghost.length === 0;
    setText(this.ghostText, ghost.length ? `reference: ${ghost.length} curve${ghost.length > 1 ? "s" : ""} pinned` : "");
    setText(this.pinButton, ghost.length ? "pin again" : "pin as reference");
  }

  /** The entries to annotate: the soloed controller alone, else every shown one. */
  private annotated(): Marked[] {
    const solo = this.focus.solo;
    return solo ? this.marked.filter((m) => m.id === solo) : this.marked;
  }

  private drawMagnitudeMarkers(u: uPlot, ratio: number): void {
    const entries = this.annotated();
    const labels: Label[] = [];
    withPlotClip(u, (ctx) => {
      for (const { colour, metrics } of entries) {
        if (metrics.crossoverHz !== null) {
          dot(ctx, u.valToPos(freqHzToDisplay(metrics.crossoverHz, this.units), "x", true), u.valToPos(0, "y", true),
            colour, ratio);
        }
        if (metrics.gmHz === null || metrics.gmDb === null) continue;
        const x = u.valToPos(freqHzToDisplay(metrics.gmHz, this.units), "x", true);
        const y0 = u.valToPos(0, "y", true);
        const y1 = u.valToPos(-metrics.gmDb, "y", true);
        segment(ctx, x, y0, y1, colour, ratio);
        dot(ctx, x, y1, colour, ratio);
        labels.push({ x, y: (y0 + y1) / 2, text: `GM ${metrics.gmDb.toFixed(1)} dB`, colour });
      }
    });
    drawLabels(u, labels, ratio);
  }

  private drawPhaseMarkers(u: uPlot, ratio: number): void {
    const entries = this.annotated();
    const labels: Label[] = [];
    withPlotClip(u, (ctx) => {
      for (const { colour, metrics } of entries) {
        if (metrics.crossoverHz === null || metrics.crossoverPhaseDeg === null || metrics.pmDeg === null) continue;
        const x = u.valToPos(freqHzToDisplay(metrics.crossoverHz, this.units), "x", true);
        const reference = metrics.crossoverPhaseDeg - metrics.pmDeg; // the odd multiple of 180° the PM is taken to
        const y0 = u.valToPos(reference, "y", true);
        const y1 = u.valToPos(metrics.crossoverPhaseDeg, "y", true);
        segment(ctx, x, y0, y1, colour, ratio);
        dot(ctx, x, y1, colour, ratio);
        labels.push({ x, y: y1, text: `PM ${metrics.pmDeg.toFixed(1)}°`, colour });
      }
    });
    drawLabels(u, labels, ratio);
  }
}

interface Label {
  x: number;
  y: number;
  text: string;
  colour: string;
}


function segment(ctx: CanvasRenderingContext2D, x: number, y0: number, y1: number, colour: string, ratio: number): void {
  ctx.strokeStyle = colour;
  ctx.lineWidth = 2 * ratio;
  ctx.setLineDash([]);
  ctx.beginPath();
  ctx.moveTo(x, y0);
  ctx.lineTo(x, y1);
  ctx.stroke();
}

function dot(ctx: CanvasRenderingContext2D, x: number, y: number, colour: string, ratio: number): void {
  ctx.fillStyle = colour;
  ctx.beginPath();
  ctx.arc(x, y, 3 * ratio, 0, 2 * Math.PI);
  ctx.fill();
}

/**
 * Labels right of their markers (left of them near the right edge), moved apart vertically so that none overlap;
 * on a white backing so they stay legible over the curves.
 */
function drawLabels(u: uPlot, labels: Label[], ratio: number): void {
  if (labels.length === 0) return;
  const ctx = u.ctx;
  const { left, top, width, height } = u.bbox;
  const lineHeight = 12 * ratio;
  ctx.save();
  ctx.font = `600 ${Math.round(10 * ratio)}px system-ui, sans-serif`;
  ctx.textAlign = "left";
  ctx.textBaseline = "middle";
  const sorted = labels.filter((l) => l.x >= left && l.x <= left + width).sort((a, b) => a.y - b.y);
  let previous = -Infinity;
  const placed = sorted.map((label) => {
    const y = Math.min(Math.max(label.y, top + lineHeight / 2, previous + lineHeight), top + height - lineHeight / 2);
    previous = y;
    return { ...label, y };
  });
  for (const label of placed) {
    const textWidth = ctx.measureText(label.text).width;
    const onLeft = label.x + 6 * ratio + textWidth > left + width;
    const x = onLeft ? label.x - 6 * ratio - textWidth : label.x + 6 * ratio;
    ctx.fillStyle = "rgba(255, 255, 255, 0.85)";
    ctx.fillRect(x - 2 * ratio, label.y - lineHeight / 2, textWidth + 4 * ratio, lineHeight);
    ctx.fillStyle = label.colour;
    ctx.fillText(label.text, x, label.y);
  }
  ctx.restore();
}
