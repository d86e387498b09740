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
  constructor(parent: HTMLElement, readonly options: { key: string; title: string; heightPx: number }, xy = false) {
    this.overlay = new CurveOverlay((u) => this.drawOverCurves(u), xy);
    this.host = el("div", { class: "chart-host" });
    this.message = el("div", { class: "chart-message", role: "status", hidden: true });
    const pngButton = el("button", { type: "button", class: "small", "data-export-png": options.key,
      title: `Save the ${options.title} plot as PNG` }, "PNG");
    pngButton.addEventListener("click", () => this.downloadPng());
    this.card = el("section", { class: "chart-card", "data-chart": options.key, "aria-label": options.title },
      el("header", { class: "chart-title" }, el("h3", {}, options.title), pngButton),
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

  /** The plot as a PNG: the uPlot canvas on white with the title and a legend of the shown curves. */
  toCanvas(): HTMLCanvasElement | null {
    if (!this.plot) return null;
    const source = this.plot.ctx.canvas;
    const ratio = uPlot.pxRatio;
    const titleHeight = Math.round(28 * ratio);
    const canvas = document.createElement("canvas");
    canvas.width = source.width;
    canvas.height = source.height + titleHeight;
    const ctx = canvas.getContext("2d")!;
    ctx.fillStyle = "#ffffff";
    ctx.fillRect(0, 0, canvas.width, canvas.height);
    ctx.fillStyle = "#111111";
    ctx.font = `${Math.round(14 * ratio)}px sans-serif`;
    ctx.fillText(this.options.title, 8 * ratio, 19 * ratio);
    ctx.drawImage(source, 0, titleHeight);
    let legendX = canvas.width - 8 * ratio;
    ctx.font = `${Math.round(11 * ratio)}px sans-serif`;
    ctx.textAlign = "right";
    for (const entry of [...this.legendEntries()].reverse()) {
      ctx.fillStyle = entry.colour;
      ctx.fillText(entry.label, legendX, 19 * ratio);
      legendX -= ctx.measureText(entry.label).width + 12 * ratio;
    }
    return canvas;
  }

  protected abstract legendEntries(): { label: string; colour: string }[];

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

  downloadPng(): void {
    this.toCanvas()?.toBlob((blob) => {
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
