// Redrawing only the curves that change: during a drag, those of the controllers the dragged parameter enters
// (the app hands the charts the other controllers' arrays unchanged, so identity tells which changed).

import uPlot from "uplot";
import { replaceSeriesData } from "./uplot-private";

/**
 * A path builder that hands back a series' last paths while what they depend on is the same: its data arrays, the
 * index range, both scales and the plot box. uPlot rebuilds every series' paths on setData; during a drag only the
 * curves of the controllers the parameter acts on change, so most paths are reused. `dataOf` lists the arrays a
 * series is drawn from.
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

/**
 * uPlot redraws everything on setData: clear, axes, grid, tick labels and every curve. Here the plot is drawn once
 * by uPlot without the changing curves and kept as a bitmap (the base); each further step with the same scales,
 * size and changing curves copies the base back and strokes only those curves, as uPlot's drawPath does, then the
 * chart's draw hooks. The pixels are uPlot's own except that the changing curves lie on top of the others. Any
 * redraw uPlot makes by itself (resize, legend toggle, zoom, new data for every curve) drops the base.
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

  /** `xy`: each series is [x values, y values] (uPlot's mode 2, the Nyquist plot). */
  constructor(private readonly afterCurves: (u: uPlot) => void, private readonly xy = false) {}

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
    for (const i of changed) replaceSeriesData(u, i, data[i]);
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
    const { left, top, width: boxWidth, height: boxHeight } = u.bbox;
    const [i0, i1] = u.series[0].idxs ?? [0, 0];
    for (const i of indices) {
      const series = u.series[i];
      if (!series.show || !series.paths) continue;
      const values = u.data[i] as unknown as (number | null)[];
      let a = 0;
      let b = values.length - 1;
      if (this.xy) {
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
