// The frequency plots' shared view: the x range they show (a default around the loop's crossovers, or the user's
// box zoom, kept across redraws and the same on every frequency plot), the controller soloed from a legend, and
// the pinned reference ghost. One FrequencyFocus for the Bode, harmonic and sensitivity plots.

import uPlot from "uplot";
import { freqHzToDisplay, type Curve } from "../numeric";
import type { FrequencyUnit } from "../state";

/** Run `draw` on the chart's canvas clipped to its plotting area (state saved and restored around it). */
export function withPlotClip(u: uPlot, draw: (ctx: CanvasRenderingContext2D) => void): void {
  const ctx = u.ctx;
  const { left, top, width, height } = u.bbox;
  ctx.save();
  ctx.beginPath();
  ctx.rect(left, top, width, height);
  ctx.clip();
  draw(ctx);
  ctx.restore();
}

/** What a frequency chart hands the focus: its key, its plot, its x (display units) and its curves. */
export interface FocusedChart {
  readonly key: string;
  readonly card: HTMLElement;
  readonly uplot: uPlot | null;
  /** The ids of its curves, in uPlot's series order (after x). */
  seriesIds(): string[];
  /** The curves drawn now: x in display units, the shown curves' values. */
  ghostSource(): { x: number[]; curves: { id: string; values: Curve }[] } | null;
}

interface GhostCurves {
  /** x in Hz, so that the ghost survives a change of units. */
  freqHz: number[];
  curves: { id: string; values: Curve }[];
}

/** Alpha of the curves that are not the soloed one. */
export const DIMMED_ALPHA = 0.2;
const GHOST_STROKE = "#8a8a8a";
const GHOST_DASH_PX = [5, 4];

const close = (a: number, b: number) => Math.abs(a - b) <= 1e-9 * Math.max(Math.abs(a), Math.abs(b));

export class FrequencyFocus {
  private readonly charts: FocusedChart[] = [];
  private defaultHz: [number, number] | null = null;
  private userHz: [number, number] | null = null;
  private soloId: string | null = null;
  private ghosts: Map<string, GhostCurves> | null = null;
  /** The units of the charts' x values (set before they render). */
  units: FrequencyUnit = "hz";
  /** Called when the range, the solo or the ghost changes (the focus bar's texts). */
  onChange: (() => void) | null = null;
  private propagating = false;

  register(chart: FocusedChart): void {
    this.charts.push(chart);
  }

  /** The range shown (Hz): the user's zoom, else the default; null before the first analysis. */
  rangeHz(): [number, number] | null {
    return this.userHz ?? this.defaultHz;
  }

  get zoomed(): boolean {
    return this.userHz !== null;
  }

  get solo(): string | null {
    return this.soloId;
  }

  get ghostIds(): string[] {
    const first = this.ghosts?.values().next().value;
    return first ? first.curves.map((c) => c.id) : [];
  }

  /** A new default range (from a committed analysis); the view follows it unless the user has zoomed. */
  setDefault(rangeHz: [number, number]): void {
    const previous = this.defaultHz;
    if (previous && close(previous[0], rangeHz[0]) && close(previous[1], rangeHz[1])) return;
    this.defaultHz = rangeHz;
    if (!this.userHz) this.applyToAll();
    this.onChange?.();
  }

  get defaultRangeHz(): [number, number] | null {
    return this.defaultHz;
  }

  /**
   * The x scale's range function. uPlot asks it with the data's extent when it scales x by itself (setData,
   * double-click): that gives the focus range, so redraws keep the view; an explicit range (a box zoom) is kept.
   */
  xRange(u: uPlot, min: number | null, max: number | null): uPlot.Range.MinMax {
    const x = u.data[0] as number[];
    const first = x[0];
    const last = x[x.length - 1];
    if (min === null || max === null) return [min, max];
    const auto = x.length > 0 && min === first && max === last;
    const range = this.rangeHz();
    if (!auto || range === null) return [min, max];
    const low = Math.max(first, freqHzToDisplay(range[0], this.units));
    const high = Math.min(last, freqHzToDisplay(range[1], this.units));
    return low < high ? [low, high] : [first, last];
  }

  /** uPlot's setScale hook: an x range other than the focus one is the user's zoom, shown on every chart. */
  scaleChanged(u: uPlot, key: string): void {
    if (key !== "x" || this.propagating) return;
    const { min, max } = u.scales.x;
    if (min === undefined || max === undefined || min === null || max === null) return;
    const shown = this.displayRange();
    const x = u.data[0] as number[];
    if (!shown) return; // before the first analysis set a default: uPlot's own initial range
    if (x.length > 0) {
      const low = Math.max(x[0], shown[0]);
      const high = Math.min(x[x.length - 1], shown[1]);
      if ((close(low, min) && close(high, max)) || !(low < high)) return;
    }
    const factor = freqHzToDisplay(1, this.units);
    this.userHz = [min / factor, max / factor];
    this.applyToAll(u);
    this.onChange?.();
  }

  /** Back to the default range (the reset-zoom button, a double-click). */
  resetZoom(): void {
    this.userHz = null;
    this.applyToAll();
    this.onChange?.();
  }

  /** Show the whole frequency grid (a zoom out to everything analysed). */
  showAll(): void {
    const x = this.charts.map((chart) => chart.uplot?.data[0] as number[] | undefined)
      .find((values) => values !== undefined && values.length > 1);
    if (!x) return;
    const factor = freqHzToDisplay(1, this.units);
    this.userHz = [x[0] / factor, x[x.length - 1] / factor];
    this.applyToAll();
    this.onChange?.();
  }

  /** Solo `id` (the others dimmed), or un-solo when it is soloed already. */
  toggleSolo(id: string): void {
    this.soloId = this.soloId === id ? null : id;
    for (const chart of this.charts) this.applySolo(chart);
    this.onChange?.();
  }

  alphaOf(id: string): number {
    return this.soloId === null || this.soloId === id ? 1 : DIMMED_ALPHA;
  }

  /** Dim the series of a chart as the solo says, redraw it when that changed anything; mark its card. */
  applySolo(chart: FocusedChart): void {
    const u = chart.uplot;
    const seriesIds = chart.seriesIds();
    let changed = false;
    if (u) {
      u.series.forEach((series, i) => {
        if (i === 0) return;
        const alpha = this.alphaOf(seriesIds[i - 1] ?? "");
        if (series.alpha !== alpha) {
          series.alpha = alpha;
          changed = true;
        }
      });
      u.root.querySelectorAll<HTMLElement>(".u-legend .u-series").forEach((row, i) => {
        if (i > 0) row.classList.toggle("solo-dimmed", this.alphaOf(seriesIds[i - 1] ?? "") < 1);
      });
      if (changed) u.redraw(false);
    }
    if (this.soloId) {
      chart.card.dataset.solo = this.soloId;
      chart.card.dataset.dimmed = seriesIds.filter((id) => id && id !== this.soloId).join(",");
    } else {
      delete chart.card.dataset.solo;
      delete chart.card.dataset.dimmed;
    }
  }

  /** Pin the curves every frequency chart shows now as the reference ghost. */
  pin(): void {
    const factor = freqHzToDisplay(1, this.units);
    this.ghosts = new Map();
    for (const chart of this.charts) {
      const source = chart.ghostSource();
      if (!source) continue;
      this.ghosts.set(chart.key, { freqHz: source.x.map((x) => x / factor),
        curves: source.curves.map((c) => ({ id: c.id, values: [...c.values] })) });
    }
    this.redrawAll();
    this.onChange?.();
  }

  unpin(): void {
    this.ghosts = null;
    this.redrawAll();
    this.onChange?.();
  }

  /** The ghost of chart `key`, under its curves (uPlot's drawAxes hook: part of the overlay's base). */
  drawGhost(u: uPlot, key: string, ratio: number): void {
    const ghost = this.ghosts?.get(key);
    if (!ghost) return;
    withPlotClip(u, (ctx) => {
      ctx.strokeStyle = GHOST_STROKE;
      ctx.lineWidth = ratio;
      ctx.setLineDash(GHOST_DASH_PX.map((d) => d * ratio));
      const xs = ghost.freqHz.map((f) => u.valToPos(freqHzToDisplay(f, this.units), "x", true));
      for (const curve of ghost.curves) {
        ctx.beginPath();
        let penDown = false;
        curve.values.forEach((value, i) => {
          if (value === null) {
            penDown = false;
            return;
          }
          const y = u.valToPos(value, "y", true);
          if (penDown) ctx.lineTo(xs[i], y);
          else ctx.moveTo(xs[i], y);
          penDown = true;
        });
        ctx.stroke();
      }
    });
  }

  /** Mark a chart's card with the ghost it draws. */
  markGhost(chart: FocusedChart): void {
    const ghost = this.ghosts?.get(chart.key);
    if (ghost) chart.card.dataset.ghost = ghost.curves.map((c) => c.id).join(",");
    else delete chart.card.dataset.ghost;
  }

  private displayRange(): [number, number] | null {
    const range = this.rangeHz();
    if (!range) return null;
    return [freqHzToDisplay(range[0], this.units), freqHzToDisplay(range[1], this.units)];
  }

  /** Set every chart's x scale (but `except`) to the focus range. */
  private applyToAll(except?: uPlot): void {
    const range = this.displayRange();
    this.propagating = true;
    try {
      for (const chart of this.charts) {
        const u = chart.uplot;
        if (!u || u === except || (u.data[0] as number[]).length === 0) continue;
        const x = u.data[0] as number[];
        const [low, high] = range
          ? [Math.max(x[0], range[0]), Math.min(x[x.length - 1], range[1])]
          : [x[0], x[x.length - 1]];
        if (!(low < high)) continue;
        if (u.scales.x.min !== undefined && close(u.scales.x.min, low) && close(u.scales.x.max!, high)) continue;
        u.setScale("x", { min: low, max: high });
      }
    } finally {
      this.propagating = false;
    }
  }

  private redrawAll(): void {
    for (const chart of this.charts) {
      chart.uplot?.redraw(false);
      this.markGhost(chart);
    }
  }
}
