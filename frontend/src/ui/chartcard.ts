// The card every chart sits in: a title bar with a PNG export button, the uPlot host, and a message overlay
// (busy, disabled, empty); with the styles the charts share.

import uPlot from "uplot";
import { formatNumber } from "../numeric";
import { download, el, setHidden, setText } from "./dom";
import { CurveOverlay, partlyChanged } from "./overlay";

export const axisFont = "11px system-ui, sans-serif";
/** Curve width in CSS pixels: one device pixel at ratio 1 is Skia's hairline path, far cheaper to rasterise. */
const CURVE_WIDTH_PX = 1;
export const gridStroke = "#e4e4e4";

/** A curve's series options, as every chart draws it: its style, visibility and path builder, no points. */
export function curveSeries(curve: { label: string; colour: string; dash?: number[]; show: boolean },
  paths: uPlot.Series.PathBuilder): uPlot.Series {
  return { label: curve.label, stroke: curve.colour, width: CURVE_WIDTH_PX, dash: curve.dash, show: curve.show, paths,
    points: { show: false } };
}

/** Which cards are on screen (at least partly): one observer for all of them. */
const onScreenCards = new WeakMap<Element, ChartCard>();
const onScreen = typeof IntersectionObserver === "undefined" ? null : new IntersectionObserver((entries) => {
  for (const entry of entries) {
    const card = onScreenCards.get(entry.target);
    if (card) card.onScreen = entry.isIntersecting;
  }
});

/** The card (title bar, PNG button, plot host, message overlay) shared by all charts. */
export abstract class ChartCard {
  readonly card: HTMLElement;
  /** Whether the card is at least partly in the viewport (true where that cannot be observed). */
  onScreen = true;
  protected readonly host: HTMLElement;
  private readonly message: HTMLElement;
  protected plot: uPlot | null = null;
  private resizeObserver: ResizeObserver;
  /** Redraws that change some curves only, as during a drag (see CurveOverlay). */
  readonly overlay: CurveOverlay;

  /** `xy`: the series are [x values, y values] (uPlot's mode 2). */
  constructor(parent: HTMLElement,
    readonly options: { key: string; title: string; heightPx: number; hint?: string }, xy = false) {
    this.overlay = new CurveOverlay((u) => this.drawOverCurves(u), xy);
    this.host = el("div", { class: "chart-host" });
    this.message = el("div", { class: "chart-message", role: "status", hidden: true });
    const pngButton = el("button", { type: "button", class: "small", "data-export-png": options.key,
      title: `Save the ${options.title} plot as PNG` }, "PNG");
    pngButton.addEventListener("click", () => void this.downloadPng());
    this.card = el("section", { class: "chart-card", "data-chart": options.key, "aria-label": options.title },
      el("header", { class: "chart-title" }, el("h3", {}, options.title),
        ...(options.hint ? [el("span", { class: "chart-hint", title: options.hint }, options.hint)] : []), pngButton),
      this.host, this.message);
    parent.append(this.card);
    this.resizeObserver = new ResizeObserver(() => this.resize());
    this.resizeObserver.observe(this.host);
    onScreenCards.set(this.card, this);
    onScreen?.observe(this.card);
  }

  protected width(): number {
    return Math.max(200, Math.floor(this.host.clientWidth));
  }

  private resize(): void {
    if (this.plot && Math.abs(this.plot.width - this.width()) > 1) {
      this.plot.setSize({ width: this.width(), height: this.options.heightPx });
    }
  }

  /** Show a message over the plot (null hides it). */
  setMessage(text: string | null): void {
    setHidden(this.message, text === null);
    setText(this.message, text ?? "");
    this.card.toggleAttribute("data-disabled", text !== null);
  }

  setBusy(busy: boolean): void {
    this.card.toggleAttribute("data-busy", busy);
  }

  /** The plot for a picture: the screen's canvas by default (a chart may draw it afresh at a higher ratio). */
  protected async exportPlot(): Promise<HTMLCanvasElement | null> {
    return this.plot?.ctx.canvas ?? null;
  }

  /**
   * The plot as a picture: the plot on white under the chart's title and a legend of the shown curves, each with
   * a sample of its line (colour, dash pattern); at the plot canvas's resolution (see exportPlot).
   */
  async toCanvas(): Promise<HTMLCanvasElement | null> {
    const plot = this.plot;
    const source = await this.exportPlot();
    if (!plot || !source) return null;
    const ratio = source.width / Math.max(1, plot.width);
    const entries = this.legendEntries();
    const measure = document.createElement("canvas").getContext("2d")!;
    const legendFont = `${Math.round(11 * ratio)}px sans-serif`;
    measure.font = legendFont;
    const sampleWidth = 26 * ratio;
    const rowHeight = 16 * ratio;
    const margin = 8 * ratio;
    // lay the legend out in rows across the width
    const placed: { entry: (typeof entries)[number]; x: number; row: number }[] = [];
    let x = margin;
    let row = 0;
    for (const entry of entries) {
      const width = sampleWidth + 4 * ratio + measure.measureText(entry.label).width;
      if (x > margin && x + width > source.width - margin) {
        row += 1;
        x = margin;
      }
      placed.push({ entry, x, row });
      x += width + 14 * ratio;
    }
    const titleHeight = Math.round(26 * ratio);
    const legendHeight = entries.length ? Math.round((row + 1) * rowHeight + 4 * ratio) : 0;
    const canvas = document.createElement("canvas");
    canvas.width = source.width;
    canvas.height = source.height + titleHeight + legendHeight;
    const ctx = canvas.getContext("2d")!;
    ctx.fillStyle = "#ffffff";
    ctx.fillRect(0, 0, canvas.width, canvas.height);
    ctx.fillStyle = "#111111";
    ctx.font = `600 ${Math.round(14 * ratio)}px sans-serif`;
    ctx.textBaseline = "middle";
    ctx.fillText(this.card.querySelector("h3")?.textContent ?? this.options.title, margin, titleHeight / 2);
    ctx.font = legendFont;
    for (const { entry, x: left, row: line } of placed) {
      const y = titleHeight + line * rowHeight + rowHeight / 2;
      ctx.strokeStyle = entry.colour;
      ctx.lineWidth = 1.5 * ratio;
      ctx.setLineDash((entry.dash ?? []).map((d) => d * ratio));
      ctx.beginPath();
      ctx.moveTo(left, y);
      ctx.lineTo(left + sampleWidth, y);
      ctx.stroke();
      ctx.setLineDash([]);
      ctx.fillStyle = "#111111";
      ctx.fillText(entry.label, left + sampleWidth + 4 * ratio, y);
    }
    ctx.drawImage(source, 0, titleHeight + legendHeight);
    return canvas;
  }

  protected abstract legendEntries(): { label: string; colour: string; dash?: number[] }[];

  /** The curves the overlay may redraw, in uPlot's series order (after the x series); none by default. */
  protected curveList(): readonly { id: string; show: boolean }[] {
    return [];
  }

  /** What the chart draws over its curves (its draw hooks). */
  protected abstract drawOverCurves(u: uPlot): void;

  /** Get ready for a drag that changes the curves of the controllers `ids` (see CurveOverlay). */
  prepareOverlay(ids: ReadonlySet<string>): void {
    const changing = partlyChanged(this.curveList().map((curve) => (curve.show ? ids.has(curve.id) : null)));
    if (this.plot && changing) this.overlay.prepare(this.plot, changing);
  }

  async downloadPng(): Promise<void> {
    const canvas = await this.toCanvas();
    canvas?.toBlob((blob) => {
      if (blob) download(`resetlab-${this.options.key}.png`, blob);
    });
  }

  protected destroyPlot(): void {
    this.plot?.destroy();
    this.plot = null;
  }
}

// Tick labels: null draws none (uPlot skips it; an empty string would still be drawn).
export function numberTicks(_u: uPlot, splits: number[]): (string | null)[] {
  return splits.map((value) => (value === null ? null : formatNumber(value, 3)));
}

/** Decade ticks only on log axes, so labels never overlap. */
export function logTicks(_u: uPlot, splits: number[]): (string | null)[] {
  return splits.map((value) => {
    const exponent = Math.log10(value);
    return Math.abs(exponent - Math.round(exponent)) < 1e-9 ? formatNumber(value, 3) : null;
  });
}
