// uPlot charts: a card with a title, a PNG export button and a message overlay (busy, disabled, empty).
// LineChart draws curves over a shared x (log frequency or time); NyquistChart draws Re/Im loci (uPlot
// mode 2 with an xy path builder).

import uPlot from "uplot";
import { formatNumber, type Curve } from "../numeric";
import { el, setAttr, setText, setHidden } from "./dom";

export interface CurveSpec {
  id: string;
  label: string;
  colour: string;
  dash?: number[];
  values: Curve;
  show: boolean;
  /** false: no legend entry (e.g. a companion curve explained in the caption). */
  legend?: boolean;
}

export interface ChartOptions {
  /** Stable hook: the card carries data-chart="<key>". */
  key: string;
  title: string;
  yLabel: string;
  logX: boolean;
  heightPx: number;
  /** Cursor sync group (frequency plots share one). */
  syncKey?: string;
  /** Connect points across nulls (time series joined from different sample times). */
  spanGaps?: boolean;
  /** Clamp the automatic y range (e.g. keep dB plots readable where integrators blow up). */
  yClampMin?: number;
  yClampMax?: number;
  /** Called when the user toggles a series in the legend. */
  onToggle?: (id: string, show: boolean) => void;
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
  readonly overlay = new CurveOverlay((u) => this.drawOverCurves(u));

  constructor(parent: HTMLElement, readonly options: { key: string; title: string; heightPx: number }) {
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
    const canvas = this.toCanvas();
    if (!canvas) return;
    canvas.toBlob((blob) => {
      if (!blob) return;
      const url = URL.createObjectURL(blob);
      const link = el("a", { href: url, download: `resetlab-${this.options.key}.png` });
      document.body.append(link);
      link.click();
      link.remove();
      setTimeout(() => URL.revokeObjectURL(url), 1000);
    });
  }

  protected destroyPlot(): void {
    this.plot?.destroy();
    this.plot = null;
  }
}

const axisFont = "11px system-ui, sans-serif";
/**
 * Curve width in CSS pixels. One device pixel at ratio 1 is drawn by Skia's hairline path, 8× faster than
 * 1.6 px in a software-rendered canvas (measured: 0.43 vs 3.4 ms for 8 curves × 320 points), which is what
 * lets every frequency plot follow a drag.
 */
const CURVE_WIDTH_PX = 1;
const gridStroke = "#e4e4e4";

/**
 * A path builder that hands back a series' last paths while what they depend on is the same: its data arrays, the
 * index range, both scales and the plot box. uPlot rebuilds every series' paths on setData; during a drag only the
 * curves of the controllers the parameter acts on change (the app keeps the other curves' arrays), so most paths
 * are reused. `dataOf` lists the arrays a series is drawn from.
 */
export function reusingPaths(build: uPlot.Series.PathBuilder,
  dataOf: (u: uPlot, seriesIdx: number) => unknown[]): uPlot.Series.PathBuilder {
  const last = new Map<number, { key: unknown[]; paths: uPlot.Series.Paths | null }>();
  return (u, seriesIdx, idx0, idx1) => {
    const { x, y } = u.scales;
    const { left, top, width, height } = u.bbox;
    const key = [...dataOf(u, seriesIdx), idx0, idx1, x.min, x.max, y.min, y.max, left, top, width, height];
    const kept = last.get(seriesIdx);
    if (kept && kept.key.length === key.length && kept.key.every((value, i) => value === key[i])) return kept.paths;
    const paths = build(u, seriesIdx, idx0, idx1);
    last.set(seriesIdx, { key, paths });
    return paths;
  };
}

/** uPlot's per-series caches (not in its types): paths, and the extent of the values (per facet in mode 2). */
type SeriesInternals = Omit<uPlot.Series, "min" | "max" | "facets"> & { min?: number | null; max?: number | null;
  _paths?: unknown; pxAlign?: number; facets?: { min: number | null; max: number | null }[] };

/**
 * Redraws in which only some curves change: during a drag, those of the controllers the dragged parameter enters
 * (the app hands the chart the other controllers' arrays unchanged, so identity tells which changed). uPlot redraws
 * everything on setData: clear, axes, grid, tick labels and every curve. Here the plot is drawn once by uPlot
 * without the changing curves and kept as a bitmap (the base); each further step with the same scales, size and
 * changing curves copies the base back and strokes only those curves, as uPlot's drawPath does, then the chart's
 * draw hooks. The pixels are uPlot's own except that the changing curves lie on top of the others. Any redraw
 * uPlot makes by itself (resize, legend toggle, zoom, new data for every curve) drops the base.
 * ω_r slider drag with every process on one core (`taskset -c 0`), p95 input → redraw of each drag, way out, 4–5
 * drags: 46–73 ms with full redraws, 22–37 ms with the base copied back and one curve stroked per plot.
 */
export class CurveOverlay {
  /** The plot without the changing curves, as an image (drawn back without a canvas snapshot each time). */
  private base: ImageBitmap | null = null;
  private baseKey = "";
  private scratch: OffscreenCanvas | null = null;
  /** Series uPlot's next redraw leaves out, to make a base of it (set by `update`, cleared by the draw hook). */
  private leftOut: number[] | null = null;
  /** The base is an ImageBitmap of an OffscreenCanvas; without them every step is uPlot's full redraw. */
  private static readonly supported = typeof OffscreenCanvas !== "undefined";
  /** Steps drawn over the base and redraws by uPlot that made one, for the bench and the browser tests. */
  readonly counts = { overBase: 0, newBase: 0 };

  constructor(private readonly afterCurves: (u: uPlot) => void) {}

  /** The series path builder, drawing nothing for the curves being left out of a base. */
  paths(build: uPlot.Series.PathBuilder): uPlot.Series.PathBuilder {
    return (u, seriesIdx, idx0, idx1) => (this.leftOut?.includes(seriesIdx) ? null : build(u, seriesIdx, idx0, idx1));
  }

  /** uPlot's draw hook, ahead of the chart's own hooks. */
  onDraw(u: uPlot): void {
    const leftOut = this.leftOut;
    this.leftOut = null;
    this.base?.close();
    this.base = null;
    if (leftOut === null) return; // uPlot redrew everything by itself: the base is stale
    const source = u.ctx.canvas;
    if (source.width > 0 && source.height > 0) { // (drawImage of an empty canvas throws)
      this.scratch ??= new OffscreenCanvas(source.width, source.height);
      if (this.scratch.width !== source.width || this.scratch.height !== source.height) {
        this.scratch.width = source.width;
        this.scratch.height = source.height;
      }
      const ctx = this.scratch.getContext("2d")!;
      ctx.globalCompositeOperation = "copy";
      ctx.drawImage(source, 0, 0);
      this.base = this.scratch.transferToImageBitmap();
      this.baseKey = CurveOverlay.key(u, leftOut, CurveOverlay.scalesOf(u));
      this.counts.newBase += 1;
    }
    this.stroke(u, leftOut);
  }

  /**
   * New arrays for the series `changed` (indices into `data`, the rest being the arrays uPlot has) and the
   * scales [x min, x max, y min, y max] uPlot's redraw would give them. Drawn over the base when it was made for
   * these series, scales and size; else uPlot redraws (`redraw`, the chart's usual setData) without them and a
   * new base is taken.
   */
  update(u: uPlot, data: unknown[], changed: number[], scales: (number | null | undefined)[], redraw: () => void): void {
    if (!CurveOverlay.supported) {
      redraw();
      return;
    }
    if (this.base === null || this.baseKey !== CurveOverlay.key(u, changed, scales)) {
      this.leftOut = changed;
      redraw();
      return;
    }
    const uData = u.data as unknown as unknown[];
    for (const i of changed) {
      uData[i] = data[i];
      // uPlot's caches of this series (paths, extent), rebuilt should it redraw by itself
      const series = u.series[i] as unknown as SeriesInternals;
      series._paths = null;
      series.min = series.max = null;
      series.facets?.forEach((facet) => { facet.min = facet.max = null; });
    }
    const ctx = u.ctx;
    ctx.save();
    ctx.globalCompositeOperation = "copy";
    ctx.drawImage(this.base, 0, 0);
    ctx.restore();
    this.stroke(u, changed);
    this.afterCurves(u);
    if (u.cursor.idx !== null && u.cursor.idx !== undefined) u.setLegend({ idx: u.cursor.idx }, false);
    this.counts.overBase += 1;
  }

  /**
   * Make the base for steps that will change `series` now, with the data and scales the plot has (a drag is about
   * to start: its first step then draws over the base too). Nothing to do when the base is made already.
   */
  prepare(u: uPlot, series: number[]): void {
    if (!CurveOverlay.supported) return;
    if (this.base !== null && this.baseKey === CurveOverlay.key(u, series, CurveOverlay.scalesOf(u))) return;
    this.leftOut = series;
    u.batch(() => u.redraw());
  }

  /** The plot's scales now: [x min, x max, y min, y max]. */
  static scalesOf(u: uPlot): (number | undefined)[] {
    return [u.scales.x.min, u.scales.x.max, u.scales.y.min, u.scales.y.max];
  }

  private static key(u: uPlot, series: number[], scales: (number | null | undefined)[]): string {
    return [series.join(), ...scales, u.ctx.canvas.width, u.ctx.canvas.height].join("|");
  }

  /** Stroke the series as uPlot's drawPath does: its path builder, style, pixel alignment, clip to the plot box. */
  private stroke(u: uPlot, indices: number[]): void {
    const ctx = u.ctx;
    const mode2 = (u as uPlot & { mode?: number }).mode === 2; // Nyquist: each series is [re, im]
    const { left, top, width: boxWidth, height: boxHeight } = u.bbox;
    const [i0, i1] = u.series[0].idxs ?? [0, 0];
    for (const i of indices) {
      const series = u.series[i] as unknown as SeriesInternals;
      if (!series.show || !series.paths) continue;
      const values = u.data[i] as unknown as (number | null)[];
      let a = 0;
      let b = values.length - 1;
      if (mode2) {
        b = (values as unknown as unknown[][])[0].length - 1;
      } else {
        // uPlot's getOuterIdxs: one point beyond the view each side, then on to the nearest value
        a = Math.min(Math.max((i0 ?? 0) - 1, 0), b);
        b = Math.min(Math.max((i1 ?? b) + 1, 0), b);
        while (values[a] == null && a > 0) a--;
        while (values[b] == null && b < values.length - 1) b++;
      }
      const paths = series.paths(u, i, a, b);
      if (!paths?.stroke) continue;
      const width = Math.round((series.width ?? 1) * uPlot.pxRatio * 1000) / 1000;
      const offset = (width % 2) / 2;
      ctx.save();
      if (series.pxAlign === 1 && offset > 0) ctx.translate(offset, offset);
      const bounds = new Path2D();
      bounds.rect(left - width / 2, top - width / 2, boxWidth + width, boxHeight + width);
      ctx.clip(bounds);
      if (paths.clip) ctx.clip(paths.clip);
      const stroke = series.stroke;
      ctx.strokeStyle = (typeof stroke === "function" ? stroke(u, i) : stroke) as string;
      ctx.lineWidth = width;
      ctx.lineJoin = "round";
      ctx.lineCap = series.cap ?? "butt";
      ctx.setLineDash(series.dash ?? []);
      ctx.globalAlpha = series.alpha ?? 1;
      if (paths.stroke instanceof Path2D) ctx.stroke(paths.stroke);
      ctx.restore();
    }
  }
}

const extents = new WeakMap<object, { from: number; to: number; min: number; max: number }>();

/** Smallest and largest value of `values[from..to]`, nulls skipped (±Infinity if none); kept per array. */
export function extent(values: (number | null | undefined)[], from: number, to: number): [number, number] {
  const known = extents.get(values);
  if (known && known.from === from && known.to === to) return [known.min, known.max];
  let min = Infinity;
  let max = -Infinity;
  for (let k = from; k <= to; k++) {
    const value = values[k];
    if (value === null || value === undefined) continue;
    if (value < min) min = value;
    if (value > max) max = value;
  }
  extents.set(values, { from, to, min, max });
  return [min, max];
}

/**
 * Indices (1-based, as uPlot's series) of the entries that are true, when some but not all of the non-null
 * entries are (null: a hidden series); null otherwise.
 */
export function partlyChanged(changedBySeries: (boolean | null)[]): number[] | null {
  const shown = changedBySeries.filter((changed) => changed !== null);
  const changed = changedBySeries.flatMap((changed, i) => (changed ? [i + 1] : []));
  return changed.length > 0 && changed.length < shown.length ? changed : null;
}

// Tick labels: null draws none (uPlot skips it; an empty string would still be drawn).
function numberTicks(_u: uPlot, splits: number[]): (string | null)[] {
  return splits.map((value) => (value === null ? null : formatNumber(value, 3)));
}

/** Decade ticks only on log axes, so labels never overlap. */
function logTicks(_u: uPlot, splits: number[]): (string | null)[] {
  return splits.map((value) => {
    const exponent = Math.log10(value);
    return Math.abs(exponent - Math.round(exponent)) < 1e-9 ? formatNumber(value, 3) : null;
  });
}

export class LineChart extends ChartCard {
  private ids: string[] = [];
  private curves: CurveSpec[] = [];
  private xLabel = "";
  private x: number[] = [];
  /** Extra drawing after the series (e.g. the Bode handles' guide lines). */
  drawHooks: ((u: uPlot) => void)[] = [];
  /** Called after every (re)build of the uPlot instance. */
  onBuild: ((u: uPlot) => void) | null = null;

  /** The automatic y range: the values' extent (clamped), padded by 5 % and rounded outwards. */
  private readonly yRange: uPlot.Range.Function;

  constructor(parent: HTMLElement, readonly chartOptions: ChartOptions) {
    super(parent, chartOptions);
    const { yClampMin, yClampMax } = chartOptions;
    this.yRange = (_u, dataMin, dataMax) => {
      if (dataMin === null || dataMax === null || !Number.isFinite(dataMin) || !Number.isFinite(dataMax)) {
        return [0, 1];
      }
      const low = yClampMin !== undefined ? Math.max(dataMin, yClampMin) : dataMin;
      let high = yClampMax !== undefined ? Math.min(dataMax, yClampMax) : dataMax;
      if (high <= low) high = low + 1;
      const pad = 0.05 * (high - low);
      const [niceLow, niceHigh] = uPlot.rangeNum(low - pad, high + pad, 0.05, true);
      return [niceLow ?? low - pad, niceHigh ?? high + pad];
    };
  }

  get uplot(): uPlot | null {
    return this.plot;
  }

  /**
   * Draw `curves` over `x`. Same curves as before: new data only (over the overlay's base when only some of the
   * arrays are new); otherwise the chart is rebuilt.
   */
  render(x: number[], curves: CurveSpec[], xLabel: string): void {
    this.x = x;
    this.curves = curves;
    const ids = curves.map((curve) => curve.id + "|" + curve.label);
    const data = [x, ...curves.map((curve) => curve.values)] as uPlot.AlignedData;
    const plot = this.plot;
    if (plot && xLabel === this.xLabel && ids.join() === this.ids.join()) {
      const redraw = () => plot.batch(() => {
        curves.forEach((curve, i) => {
          if (plot.series[i + 1].show !== curve.show) plot.setSeries(i + 1, { show: curve.show }, false);
        });
        plot.setData(data);
      });
      const changed = x === plot.data[0] && curves.every((curve, i) => plot.series[i + 1].show === curve.show)
        ? partlyChanged(curves.map((curve, i) => (curve.show ? curve.values !== plot.data[i + 1] : null))) : null;
      if (changed) this.overlay.update(plot, data, changed, this.scalesAfter(plot, data), redraw);
      else redraw();
    } else {
      this.destroyPlot();
      this.ids = ids;
      this.xLabel = xLabel;
      this.plot = new uPlot(this.buildOptions(curves, xLabel), data, this.host);
      const legendRows = this.plot.root.querySelectorAll<HTMLElement>(".u-legend .u-series");
      curves.forEach((curve, i) => {
        if (curve.legend === false && legendRows[i + 1]) legendRows[i + 1].hidden = true;
      });
      this.onBuild?.(this.plot);
    }
    setAttr(this.card, "data-series-shown", curves
      .filter((curve) => curve.show && curve.values.some((value) => value !== null))
      .map((curve) => curve.id)
      .join(","));
  }

  /**
   * The scales [x min, x max, y min, y max] uPlot's setData(data) would give: the x range of the whole grid,
   * the y range of the shown series' values in view (as uPlot's setScales and getMinMax find them).
   */
  private scalesAfter(u: uPlot, data: uPlot.AlignedData): (number | null | undefined)[] {
    const x = data[0] as number[];
    const xRange = u.scales.x.range;
    if (typeof xRange !== "function" || x.length === 0) return [];
    const [xMin, xMax] = xRange(u, x[0], x[x.length - 1], "x");
    const [i0, i1] = u.series[0].idxs ?? [0, x.length - 1];
    let low = Infinity;
    let high = -Infinity;
    u.series.forEach((series, i) => {
      if (i === 0 || !series.show || series.auto === false) return;
      const [min, max] = extent(data[i] as (number | null | undefined)[], i0 ?? 0, i1 ?? x.length - 1);
      low = Math.min(low, min);
      high = Math.max(high, max);
    });
    const [yMin, yMax] = this.yRange(u, low === Infinity ? null! : low, high === -Infinity ? null! : high, "y");
    return [xMin, xMax, yMin, yMax];
  }

  clear(): void {
    this.destroyPlot();
    this.ids = [];
    this.curves = [];
    this.card.dataset.seriesShown = "";
  }

  /** The y value of curve `id` at x (linear interpolation on the shown data), or null. */
  valueAt(id: string, xValue: number): number | null {
    const index = this.curves.findIndex((curve) => curve.id === id);
    if (index < 0 || !this.curves[index].show || this.x.length === 0) return null;
    const values = this.curves[index].values;
    const hi = this.x.findIndex((value) => value >= xValue);
    if (hi <= 0) return hi === 0 ? values[0] : null;
    const lo = hi - 1;
    const a = values[lo];
    const b = values[hi];
    if (a === null || b === null) return a ?? b;
    const fraction = this.chartOptions.logX
      ? Math.log(xValue / this.x[lo]) / Math.log(this.x[hi] / this.x[lo])
      : (xValue - this.x[lo]) / (this.x[hi] - this.x[lo]);
    return a + fraction * (b - a);
  }

  protected curveList() {
    return this.curves;
  }

  protected drawOverCurves(u: uPlot): void {
    this.drawHooks.forEach((hook) => hook(u));
  }

  protected legendEntries() {
    return this.curves.filter((curve) => curve.show && curve.legend !== false)
      .map((curve) => ({ label: curve.label, colour: curve.colour }));
  }

  private buildOptions(curves: CurveSpec[], xLabel: string): uPlot.Options {
    const { logX, heightPx, syncKey, spanGaps, yLabel, onToggle } = this.chartOptions;
    const paths = this.overlay.paths(reusingPaths(uPlot.paths.linear!(), (u, i) => [u.data[0], u.data[i]]));
    return {
      width: this.width(),
      height: heightPx,
      pxAlign: 0,
      legend: { show: true, live: true },
      cursor: {
        sync: syncKey ? { key: syncKey, setSeries: false } : undefined,
        points: { size: 5 },
        drag: { x: true, y: false, setScale: true },
      },
      scales: {
        x: logX ? { time: false, distr: 3, log: 10 } : { time: false },
        y: { range: this.yRange },
      },
      axes: [
        { label: xLabel, font: axisFont, labelFont: axisFont, grid: { stroke: gridStroke, width: 1 },
          ticks: { stroke: gridStroke }, values: logX ? logTicks : numberTicks, size: 36, labelSize: 16 },
        { label: yLabel, font: axisFont, labelFont: axisFont, grid: { stroke: gridStroke, width: 1 },
          ticks: { stroke: gridStroke }, values: numberTicks, size: 52, labelSize: 16 },
      ],
      series: [
        { label: xLabel, value: (_u, value) => formatNumber(value, 4) },
        ...curves.map((curve) => ({
          label: curve.label,
          stroke: curve.colour,
          width: CURVE_WIDTH_PX,
          dash: curve.dash,
          show: curve.show,
          spanGaps: spanGaps ?? false,
          paths,
          points: { show: false },
          value: (_u: uPlot, value: number | null) => formatNumber(value, 4),
        })),
      ],
      hooks: {
        draw: [(u) => this.overlay.onDraw(u), (u) => this.drawOverCurves(u)],
        setSeries: [
          (u, seriesIndex, opts) => {
            if (seriesIndex === null || opts.show === undefined || !onToggle) return;
            const curve = this.curves[seriesIndex - 1];
            if (curve) onToggle(curve.id, u.series[seriesIndex].show ?? true);
          },
        ],
      },
    };
  }
}

export interface NyquistCurve {
  id: string;
  label: string;
  colour: string;
  dash?: number[];
  re: Curve;
  im: Curve;
  show: boolean;
}

/** The unit circle and the critical point −1 of a Nyquist plot. */
function drawCriticalPoint(u: uPlot): void {
  const ctx = u.ctx;
  ctx.save();
  const cx = u.valToPos(-1, "x", true);
  const cy = u.valToPos(0, "y", true);
  const radiusPx = Math.abs(u.valToPos(0, "x", true) - cx);
  ctx.beginPath();
  ctx.rect(u.bbox.left, u.bbox.top, u.bbox.width, u.bbox.height);
  ctx.clip();
  ctx.strokeStyle = "#999";
  ctx.setLineDash([4, 4]);
  ctx.beginPath();
  ctx.arc(u.valToPos(0, "x", true), cy, radiusPx, 0, 2 * Math.PI); // unit circle
  ctx.stroke();
  ctx.setLineDash([]);
  ctx.strokeStyle = "#d00";
  ctx.lineWidth = 2 * uPlot.pxRatio;
  const arm = 5 * uPlot.pxRatio;
  ctx.beginPath();
  ctx.moveTo(cx - arm, cy - arm);
  ctx.lineTo(cx + arm, cy + arm);
  ctx.moveTo(cx - arm, cy + arm);
  ctx.lineTo(cx + arm, cy - arm);
  ctx.stroke();
  ctx.restore();
}

/** Nyquist plot of the DF loop: each curve is drawn as a polyline in the Re/Im plane around −1. */
export class NyquistChart extends ChartCard {
  private curves: NyquistCurve[] = [];
  private ids = "";
  private spanRe: [number, number] = [-3, 1];
  private spanIm: [number, number] = [-2.5, 1.5];

  constructor(parent: HTMLElement, options: { key: string; title: string; heightPx: number }) {
    super(parent, options);
    const views: [string, [number, number], [number, number]][] = [
      ["near −1", [-3, 1], [-2.5, 1.5]],
      ["wide", [-12, 4], [-10, 6]],
    ];
    const select = el("select", { "aria-label": "Nyquist view", class: "small" },
      ...views.map(([label], i) => el("option", { value: i }, label)));
    select.addEventListener("change", () => {
      const [, re, im] = views[Number(select.value)];
      this.spanRe = re;
      this.spanIm = im;
      this.rebuild();
    });
    this.card.querySelector(".chart-title")!.insertBefore(select, this.card.querySelector("[data-export-png]"));
  }

  render(curves: NyquistCurve[]): void {
    this.curves = curves;
    const ids = curves.map((curve) => curve.id).join();
    const data = [null, ...curves.map((curve) => [curve.re, curve.im])] as unknown as uPlot.AlignedData;
    const plot = this.plot;
    if (plot && ids === this.ids) {
      const redraw = () => plot.batch(() => {
        curves.forEach((curve, i) => {
          if (plot.series[i + 1].show !== curve.show) plot.setSeries(i + 1, { show: curve.show }, false);
        });
        plot.setData(data, false);
      });
      const drawn = plot.data as unknown as [Curve, Curve][];
      const changed = curves.every((curve, i) => plot.series[i + 1].show === curve.show)
        ? partlyChanged(curves.map((curve, i) => (curve.show ? curve.re !== drawn[i + 1][0] || curve.im !== drawn[i + 1][1] : null)))
        : null;
      // fixed ranges: setData(data, false) keeps the scales
      if (changed) this.overlay.update(plot, data as unknown[], changed, CurveOverlay.scalesOf(plot), redraw);
      else redraw();
    } else {
      this.ids = ids;
      this.rebuild();
    }
    setAttr(this.card, "data-series-shown", curves.filter((curve) => curve.show).map((curve) => curve.id).join(","));
  }

  private rebuild(): void {
    this.destroyPlot();
    const data = [null, ...this.curves.map((curve) => [curve.re, curve.im])] as unknown as uPlot.AlignedData;
    this.plot = new uPlot(this.buildOptions(), data, this.host);
  }

  protected legendEntries() {
    return this.curves.filter((curve) => curve.show).map((curve) => ({ label: curve.label, colour: curve.colour }));
  }

  protected curveList() {
    return this.curves;
  }

  protected drawOverCurves(u: uPlot): void {
    drawCriticalPoint(u);
  }

  private buildOptions(): uPlot.Options {
    const xyPath: uPlot.Series.PathBuilder = (u, seriesIndex) => {
      const [re, im] = u.data[seriesIndex] as unknown as [Curve, Curve];
      const stroke = new Path2D();
      let penDown = false;
      for (let i = 0; i < re.length; i++) {
        const x = re[i];
        const y = im[i];
        if (x === null || y === null) {
          penDown = false;
          continue;
        }
        const px = u.valToPos(x, "x", true);
        const py = u.valToPos(y, "y", true);
        if (penDown) stroke.lineTo(px, py);
        else stroke.moveTo(px, py);
        penDown = true;
      }
      const clip = new Path2D();
      clip.rect(u.bbox.left, u.bbox.top, u.bbox.width, u.bbox.height);
      return { stroke, fill: undefined, clip };
    };
    const paths = this.overlay.paths(reusingPaths(xyPath, (u, i) => [...(u.data[i] as unknown as Curve[])]));
    return {
      mode: 2,
      width: this.width(),
      height: this.options.heightPx,
      legend: { show: false },
      cursor: { show: false },
      scales: {
        x: { time: false, auto: false, range: () => this.spanRe },
        y: { auto: false, range: () => this.spanIm },
      },
      axes: [
        { label: "Re L", font: axisFont, labelFont: axisFont, grid: { stroke: gridStroke }, values: numberTicks,
          size: 36, labelSize: 16 },
        { label: "Im L", font: axisFont, labelFont: axisFont, grid: { stroke: gridStroke }, values: numberTicks,
          size: 44, labelSize: 16 },
      ],
      series: [
        {},
        ...this.curves.map((curve) => ({
          label: curve.label,
          stroke: curve.colour,
          width: CURVE_WIDTH_PX,
          dash: curve.dash,
          show: curve.show,
          paths,
          points: { show: false },
          facets: [{ scale: "x", auto: false }, { scale: "y", auto: false }],
        })),
      ] as uPlot.Series[],
      hooks: { draw: [(u) => this.overlay.onDraw(u), (u) => this.drawOverCurves(u)] },
    };
  }
}
