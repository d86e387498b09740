// The design map's logic without the DOM: axis specs and their values, the metrics' labels, the colour scale, the
// contour at a level (marching squares), the hit test from a pixel to a cell and the current design's position.
// Axis 0 is the rows (the map's y, bottom to top), axis 1 the columns (x); one axis is one row along x.

export type AxisScale = "linear" | "log";

export interface AxisSpec {
  name: string;
  min: number;
  max: number;
  points: number;
  scale: AxisScale;
}

export const MAX_AXIS_POINTS = 100;

export const MAP_METRICS = {
  pm_deg: { label: "phase margin", unit: "°", simulated: false },
  crossover_hz: { label: "crossover", unit: "Hz", simulated: false },
  gm_db: { label: "gain margin", unit: "dB", simulated: false },
  peak_sensitivity_db: { label: "peak |S|", unit: "dB", simulated: false },
  lead_deg_at_wc: { label: "reset phase lead at ω_c", unit: "°", simulated: false },
  stable: { label: "stable (base-linear, PM > 0)", unit: "", simulated: false },
  cl_peak_db: { label: "simulated error peak at the sine's frequency", unit: "dB", simulated: true },
  rms: { label: "simulated error RMS (sine)", unit: "µm", simulated: true },
  max: { label: "simulated error max (sine)", unit: "µm", simulated: true },
} as const;

export type MapMetric = keyof typeof MAP_METRICS;

/** The values of an axis, as the server spaces them (numpy's linspace / logspace). */
export function axisValues(axis: AxisSpec): number[] {
  const n = axis.points;
  if (n === 1) return [axis.min];
  const out: number[] = [];
  if (axis.scale === "log") {
    const a = Math.log10(axis.min), b = Math.log10(axis.max);
    for (let i = 0; i < n; i++) out.push(10 ** (a + ((b - a) * i) / (n - 1)));
  } else {
    for (let i = 0; i < n; i++) out.push(axis.min + ((axis.max - axis.min) * i) / (n - 1));
  }
  return out;
}

/** Why an axis cannot be swept (in the UI's words), or null. ``bounds``: the parameter's [min, max]. */
export function axisProblem(axis: AxisSpec, bounds: [number, number], label: string): string | null {
  if (![axis.min, axis.max, axis.points].every(Number.isFinite)) return `${label}: the range needs numbers`;
  if (!Number.isInteger(axis.points) || axis.points < 1 || axis.points > MAX_AXIS_POINTS) {
    return `${label}: points must be a whole number from 1 to ${MAX_AXIS_POINTS}`;
  }
  if (axis.points > 1 && !(axis.min < axis.max)) return `${label}: the range's start must be below its end`;
  if (axis.scale === "log" && axis.min <= 0) return `${label}: a log range needs positive ends`;
  if (axis.min < bounds[0] || axis.max > bounds[1]) {
    return `${label}: the range must lie within [${bounds[0]}, ${bounds[1]}]`;
  }
  return null;
}

/** A default range around a parameter's current value: γ over [-0.5, 0.5], a frequency a decade around it (log),
 * clipped to the parameter's bounds. */
export function defaultAxis(name: string, value: number, bounds: [number, number], points = 21): AxisSpec {
  if (name === "gamma") return { name, min: -0.5, max: 0.5, points, scale: "linear" };
  if (name.endsWith("_rad_s") || name === "k_p") {
    const lo = Math.max(bounds[0], value / Math.sqrt(10)), hi = Math.min(bounds[1], value * Math.sqrt(10));
    return { name, min: round3(lo), max: round3(hi), points, scale: "log" };
  }
  return { name, min: bounds[0], max: bounds[1], points, scale: "linear" };
}

function round3(x: number): number {
  return Number(x.toPrecision(3));
}

/** The grid of a status's result as rows (axis 0) of columns (axis 1); one axis: one row. */
export function asRows(values: (number | null)[] | (number | null)[][], axes: number): (number | null)[][] {
  if (axes === 1) return [values as (number | null)[]];
  return values as (number | null)[][];
}

export interface ColourRange {
  min: number;
  max: number;
}

/** The finite extent of the values (null when there is none); a flat map gets a unit span around its value. */
export function colourRange(rows: (number | null)[][]): ColourRange | null {
  let min = Infinity, max = -Infinity;
  for (const row of rows) {
    for (const v of row) {
      if (v === null || !Number.isFinite(v)) continue;
      if (v < min) min = v;
      if (v > max) max = v;
    }
  }
  if (min === Infinity) return null;
  if (min === max) return { min: min - 0.5, max: max + 0.5 };
  return { min, max };
}

// viridis at 9 stops (matplotlib's), interpolated linearly in RGB
const VIRIDIS: [number, number, number][] = [
  [68, 1, 84], [71, 45, 123], [59, 82, 139], [44, 114, 142], [33, 145, 140], [40, 174, 128], [94, 201, 98],
  [170, 220, 50], [253, 231, 37],
];
export const MISSING_RGB: [number, number, number] = [190, 190, 190];

/** The colour of ``value`` on ``range`` (viridis, low → dark); grey for null or non-finite. */
export function colourOf(value: number | null, range: ColourRange): [number, number, number] {
  if (value === null || !Number.isFinite(value)) return MISSING_RGB;
  const t = Math.min(1, Math.max(0, (value - range.min) / (range.max - range.min)));
  const x = t * (VIRIDIS.length - 1);
  const i = Math.min(VIRIDIS.length - 2, Math.floor(x));
  const f = x - i;
  const a = VIRIDIS[i], b = VIRIDIS[i + 1];
  return [0, 1, 2].map((k) => Math.round(a[k] + (b[k] - a[k]) * f)) as [number, number, number];
}

/** A contour segment in cell coordinates: x along the columns (0 = first column's centre), y along the rows. */
export interface Segment {
  x0: number;
  y0: number;
  x1: number;
  y1: number;
}

/**
 * The contour of ``rows`` at ``level`` by marching squares over the cell centres: the segments where the values
 * cross the level, linearly interpolated along each square's edges (squares with a null corner are skipped; a
 * saddle is split by the centre's mean). One row is treated as two equal rows, so a crossing along it is a line
 * across the strip, from y = -0.5 to y = 0.5.
 */
export function contourSegments(rows: (number | null)[][], level: number): Segment[] {
  const single = rows.length === 1;
  const grid = single ? [rows[0], rows[0]] : rows;
  const ny = grid.length, nx = grid[0]?.length ?? 0;
  const out: Segment[] = [];
  const y = (j: number) => (single ? j - 0.5 : j);
  for (let j = 0; j + 1 < ny; j++) {
    for (let i = 0; i + 1 < nx; i++) {
      const a = grid[j][i], b = grid[j][i + 1], c = grid[j + 1][i + 1], d = grid[j + 1][i];
      if (a === null || b === null || c === null || d === null) continue;
      if (![a, b, c, d].every(Number.isFinite)) continue;
      const code = (a >= level ? 1 : 0) | (b >= level ? 2 : 0) | (c >= level ? 4 : 0) | (d >= level ? 8 : 0);
      if (code === 0 || code === 15) continue;
      const t = (p: number, q: number) => (level - p) / (q - p);
      // edge points: bottom (a→b), right (b→c), top (d→c), left (a→d)
      const bottom = { x: i + t(a, b), y: y(j) };
      const right = { x: i + 1, y: y(j) + t(b, c) * (y(j + 1) - y(j)) };
      const top = { x: i + t(d, c), y: y(j + 1) };
      const left = { x: i, y: y(j) + t(a, d) * (y(j + 1) - y(j)) };
      const seg = (p: { x: number; y: number }, q: { x: number; y: number }) =>
        out.push({ x0: p.x, y0: p.y, x1: q.x, y1: q.y });
      switch (code) {
        case 1: case 14: seg(left, bottom); break;
        case 2: case 13: seg(bottom, right); break;
        case 3: case 12: seg(left, right); break;
        case 4: case 11: seg(right, top); break;
        case 6: case 9: seg(bottom, top); break;
        case 7: case 8: seg(left, top); break;
        case 5: case 10: {
          const centreAbove = (a + b + c + d) / 4 >= level;
          if ((code === 5) === centreAbove) { seg(left, top); seg(bottom, right); }
          else { seg(left, bottom); seg(right, top); }
          break;
        }
      }
    }
  }
  return out;
}

/** The plot area of the map in CSS pixels. */
export interface PlotBox {
  left: number;
  top: number;
  width: number;
  height: number;
}

/** The cell under (px, py), or null outside the plot: ``row`` along axis 0 (bottom row 0), ``col`` along axis 1. */
export function hitTest(px: number, py: number, box: PlotBox, rows: number, cols: number):
  { row: number; col: number } | null {
  const x = (px - box.left) / box.width, yFromBottom = (box.top + box.height - py) / box.height;
  if (x < 0 || x >= 1 || yFromBottom < 0 || yFromBottom >= 1) return null;
  return { row: Math.min(rows - 1, Math.floor(yFromBottom * rows)), col: Math.min(cols - 1, Math.floor(x * cols)) };
}

/** Where ``value`` lies along an axis's cells, in cell coordinates (0 = the first cell's centre; log axes
 * interpolate in log10); null off the axis (more than half a cell beyond its ends). */
export function cellCoordinate(value: number, values: readonly number[], scale: AxisScale): number | null {
  const n = values.length;
  if (n === 1) return Math.abs(value - values[0]) <= Math.abs(values[0]) * 1e-9 ? 0 : null;
  const f = scale === "log" ? Math.log10 : (v: number) => v;
  if (scale === "log" && value <= 0) return null;
  const a = f(values[0]), b = f(values[n - 1]);
  const pos = ((f(value) - a) / (b - a)) * (n - 1);
  return pos < -0.5 || pos > n - 0.5 ? null : pos;
}

/** The centre of cell coordinate (x, y) in CSS pixels of ``box`` (``cols`` × ``rows`` cells). */
export function cellToPixel(x: number, y: number, box: PlotBox, rows: number, cols: number): { px: number; py: number } {
  return { px: box.left + ((x + 0.5) / cols) * box.width, py: box.top + box.height - ((y + 0.5) / rows) * box.height };
}
