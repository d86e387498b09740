// uPlot charts: LineChart draws curves over a shared x (log frequency or time); NyquistChart draws Re/Im loci
// (uPlot mode 2 with an xy path builder).

import uPlot from "uplot";
import { formatNumber, type Curve } from "../numeric";
import { axisFont, ChartCard, curveSeries, gridStroke, logTicks, numberTicks } from "./chartcard";
import { el, setAttr } from "./dom";
import type { FrequencyFocus } from "./focus";
import { CurveOverlay, extent, partlyChanged, reusingPaths } from "./overlay";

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
  /** The frequency plots' shared view (x range, solo, ghost); the legend's names then solo a controller. */
  focus?: FrequencyFocus;
  /** Horizontal reference lines under the curves (0 dB, −180°). */
  referenceLines?: { value: number; label: string }[];
  /** A hint shown in the title bar, not in an exported picture (e.g. what can be dragged). */
  hint?: string;
  /** The y tick steps uPlot may choose from (e.g. multiples of 45° for a phase). */
  yIncrs?: number[];
}

export class LineChart extends ChartCard {
  private ids: string[] = [];
  private curves: CurveSpec[] = [];
  private xLabel = "";
  private x: number[] = [];
  /** Extra drawing after the series on screen (e.g. the Bode handles' guide lines). */
  drawHooks: ((u: uPlot) => void)[] = [];
  /** Drawn after the series on screen and in an exported picture (margin markers); `ratio`: canvas px per CSS px. */
  annotationHooks: ((u: uPlot, ratio: number) => void)[] = [];
  /** Called after every (re)build of the uPlot instance. */
  onBuild: ((u: uPlot) => void) | null = null;

  /** The automatic y range: the values' extent (clamped), padded by 5 % and rounded outwards. */
  private readonly yRange: uPlot.Range.Function;

  constructor(parent: HTMLElement, readonly chartOptions: ChartOptions) {
    super(parent, chartOptions);
    chartOptions.focus?.register(this);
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

  get key(): string {
    return this.chartOptions.key;
  }

  seriesIds(): string[] {
    return this.curves.map((curve) => curve.id);
  }

  /** The shown curves now (what a pinned ghost keeps). */
  ghostSource(): { x: number[]; curves: { id: string; values: Curve }[] } | null {
    if (!this.plot || this.x.length === 0) return null;
    return { x: this.x, curves: this.curves.filter((c) => c.show && c.legend !== false)
      .map((c) => ({ id: c.id, values: c.values })) };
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
      const focus = this.chartOptions.focus;
      if (focus) {
        focus.applySolo(this);
        focus.markGhost(this);
      }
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
    this.annotationHooks.forEach((hook) => hook(u, uPlot.pxRatio));
  }

  /** Under the curves (after the grid): the reference lines and the pinned ghost. */
  private drawUnderCurves(u: uPlot, ratio: number): void {
    const lines = this.chartOptions.referenceLines;
    if (lines) drawReferenceLines(u, lines, ratio);
    this.chartOptions.focus?.drawGhost(u, this.chartOptions.key, ratio);
  }

  /**
   * The plot drawn afresh for a picture at (at least) 2 canvas pixels per CSS pixel: the same data, x range,
   * curves (colours, dash patterns) and annotations, without the cursor, legend or handles.
   */
  protected async exportPlot(): Promise<HTMLCanvasElement | null> {
    const plot = this.plot;
    if (!plot) return null;
    const ratio = Math.max(2, uPlot.pxRatio);
    if (ratio === uPlot.pxRatio) {
      return plot.ctx.canvas; // the screen's canvas has that resolution already
    }
    const scale = ratio / uPlot.pxRatio;
    const host = el("div", { "aria-hidden": "true", style: "position: fixed; left: -100000px; top: 0;" });
    document.body.append(host);
    try {
      const drawn = new Promise<void>((resolve) => {
        const options = this.buildOptions(this.curves, this.xLabel, { scale, resolve, width: plot.width });
        const copy = new uPlot(options, plot.data, host);
        const { min, max } = plot.scales.x;
        if (min !== undefined && max !== undefined) copy.batch(() => copy.setScale("x", { min, max }));
      });
      await drawn;
      const canvas = host.querySelector("canvas");
      const out = document.createElement("canvas");
      if (!canvas) return null;
      out.width = canvas.width;
      out.height = canvas.height;
      out.getContext("2d")!.drawImage(canvas, 0, 0);
      return out;
    } finally {
      host.remove();
    }
  }

  /** Legend names solo a controller (its colour box still shows/hides it); a double-click resets the zoom. */
  private bindFocus(u: uPlot): void {
    const focus = this.chartOptions.focus;
    if (!focus) return;
    u.over.addEventListener("dblclick", () => focus.resetZoom());
    const legend = u.root.querySelector<HTMLElement>(".u-legend");
    legend?.addEventListener("click", (event) => {
      const target = event.target as HTMLElement;
      const row = target.closest<HTMLElement>(".u-series");
      if (!row || target.closest(".u-marker")) return; // the colour box: uPlot's show/hide
      const index = [...legend.querySelectorAll(".u-series")].indexOf(row);
      const curve = this.curves[index - 1];
      if (!curve) return;
      event.stopPropagation();
      focus.toggleSolo(curve.id);
    }, true);
  }

  protected legendEntries() {
    return this.curves.filter((curve) => curve.show && curve.legend !== false)
      .map((curve) => ({ label: curve.label, colour: curve.colour, dash: curve.dash }));
  }

  /**
   * uPlot's options for the curves. `picture`: for an exported picture, everything `scale` times larger in CSS
   * pixels (so at scale × the screen's resolution), no cursor, legend or interaction; `resolve` after its draw.
   */
  private buildOptions(curves: CurveSpec[], xLabel: string,
    picture?: { scale: number; resolve: () => void; width: number }): uPlot.Options {
    const { logX, heightPx, syncKey, spanGaps, yLabel, onToggle, focus, yIncrs } = this.chartOptions;
    const scale = picture?.scale ?? 1;
    const paths = picture ? uPlot.paths.linear!()
      : this.overlay.paths(reusingPaths(uPlot.paths.linear!(), (u, i) => [u.data[0], u.data[i]]));
    const font = scale === 1 ? axisFont : axisFont.replace(/^(\d+)px/, (_m, px) => `${Number(px) * scale}px`);
    const axis = { font, labelFont: font, grid: { stroke: gridStroke, width: scale },
      ticks: { stroke: gridStroke, width: scale, size: 10 * scale }, gap: 5 * scale, labelSize: 16 * scale };
    const hooks: uPlot.Hooks.Arrays = picture ? {
      drawAxes: [(u) => this.drawUnderCurves(u, uPlot.pxRatio * scale)],
      draw: [(u) => {
        this.annotationHooks.forEach((hook) => hook(u, uPlot.pxRatio * scale));
        picture.resolve();
      }],
    } : {
      drawAxes: [(u) => this.drawUnderCurves(u, uPlot.pxRatio)],
      draw: [(u) => this.overlay.onDraw(u), (u) => this.drawOverCurves(u)],
      setScale: [(u, key) => {
        focus?.scaleChanged(u, key);
        if (key === "x" && logX) { // the x range shown (display units), for the tests
          setAttr(this.card, "data-x-min", formatNumber(u.scales.x.min, 6));
          setAttr(this.card, "data-x-max", formatNumber(u.scales.x.max, 6));
        }
      }],
      ready: [(u) => this.bindFocus(u)],
      setSeries: [
        (u, seriesIndex, opts) => {
          if (seriesIndex === null || opts.show === undefined || !onToggle) return;
          const curve = this.curves[seriesIndex - 1];
          if (curve) onToggle(curve.id, u.series[seriesIndex].show ?? true);
        },
      ],
    };
    return {
      width: picture ? picture.width * scale : this.width(),
      height: heightPx * scale,
      pxAlign: 0,
      legend: { show: !picture, live: true },
      cursor: picture ? { show: false } : {
        sync: syncKey ? { key: syncKey, setSeries: false } : undefined,
        points: { size: 5 },
        drag: { x: true, y: false, setScale: true },
      },
      scales: {
        x: logX ? { time: false, distr: 3, log: 10, range: focus ? (u, min, max) => focus.xRange(u, min, max) : undefined }
          : { time: false },
        y: { range: this.yRange },
      },
      axes: [
        { ...axis, label: xLabel, values: logX ? logTicks : numberTicks, size: 36 * scale, space: 50 * scale },
        { ...axis, label: yLabel, values: numberTicks, size: 52 * scale, space: 30 * scale, incrs: yIncrs },
      ],
      series: [
        { label: xLabel, value: (_u, value) => formatNumber(value, 4) },
        ...curves.map((curve) => ({
          ...curveSeries(curve, paths),
          width: (curveSeries(curve, paths).width ?? 1) * scale,
          dash: curve.dash?.map((d) => d * scale),
          alpha: picture ? 1 : focus?.alphaOf(curve.id) ?? 1,
          spanGaps: spanGaps ?? false,
          value: (_u: uPlot, value: number | null) => formatNumber(value, 4),
        })),
      ],
      hooks,
    };
  }
}

/** Horizontal lines at fixed y values with their labels at the right edge, clipped to the plot box. */
function drawReferenceLines(u: uPlot, lines: { value: number; label: string }[], ratio: number): void {
  const { min, max } = u.scales.y;
  if (min === undefined || max === undefined) return;
  const ctx = u.ctx;
  const { left, top, width, height } = u.bbox;
  ctx.save();
  ctx.strokeStyle = "#6b6b6b";
  ctx.fillStyle = "#555555";
  ctx.lineWidth = ratio;
  ctx.font = `${Math.round(10 * ratio)}px system-ui, sans-serif`;
  ctx.textAlign = "right";
  ctx.textBaseline = "bottom";
  for (const line of lines) {
    if (line.value < min || line.value > max) continue;
    const y = Math.round(u.valToPos(line.value, "y", true)) + 0.5;
    if (y < top || y > top + height) continue;
    ctx.beginPath();
    ctx.moveTo(left, y);
    ctx.lineTo(left + width, y);
    ctx.stroke();
    ctx.fillText(line.label, left + width - 4 * ratio, y - 2 * ratio);
  }
  ctx.restore();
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
    super(parent, options, true);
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
          ...curveSeries(curve, paths),
          facets: [{ scale: "x", auto: false }, { scale: "y", auto: false }],
        })),
      ] as uPlot.Series[],
      hooks: { draw: [(u) => this.overlay.onDraw(u), (u) => this.drawOverCurves(u)] },
    };
  }
}
