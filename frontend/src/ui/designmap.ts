// The "Design map" panel: one or two parameters of a preset over their ranges (log or linear), a metric, computed
// on the server as a background sweep (POST /api/sweep, polled every 300 ms, cancelled with DELETE) and drawn as a
// heatmap on a canvas with the contour where the phase margin crosses the PM floor and the current design marked;
// the hover reads a cell's values, a click applies that design.

import { describeError } from "../api";
import {
  asRows, axisProblem, cellCoordinate, cellToPixel, colourOf, colourRange, contourSegments, defaultAxis,
  hitTest, MAP_METRICS, MAX_AXIS_POINTS, type AxisSpec, type ColourRange, type MapMetric, type PlotBox, type Segment,
} from "../designmap";
import { displayToRadS, formatNumber, radSToDisplay, unitLabel } from "../numeric";
import { FRF_NO_TIME_MODEL, plantSupportsTimeDomain, type DesignSpec, type DesignState } from "../state";
import type { DesignStore } from "../store";
import type { SweepRequest, SweepStarted, SweepStatus } from "../types";
import { el, setAttr, setHidden, setProp, setText } from "./dom";
import "./designmap.css";

export const MAP_POLL_MS = 300;
const CANVAS = { width: 640, height: 380 };
const BOX: PlotBox = { left: 70, top: 12, width: CANVAS.width - 70 - 16, height: CANVAS.height - 12 - 52 };

export interface DesignMapContext {
  request(id: string, grid: SweepRequest["grid"], metrics: SweepRequest["metrics"], durationS: number): SweepRequest;
  start(request: SweepRequest, signal: AbortSignal): Promise<SweepStarted>;
  poll(jobId: string, signal: AbortSignal): Promise<SweepStatus>;
  cancel(jobId: string): Promise<SweepStatus>;
  onBusy(busy: boolean): void;
}

interface AxisControls {
  name: HTMLSelectElement;
  min: HTMLInputElement;
  max: HTMLInputElement;
  points: HTMLInputElement;
  scale: HTMLSelectElement;
  row: HTMLElement;
}

interface DrawnMap {
  status: SweepStatus;
  metric: MapMetric;
  rows: (number | null)[][];
  pm: (number | null)[][] | null;
  range: ColourRange | null;
  axes: AxisSpec[];
  values: number[][];
  pmFloorDeg: number;
  /** The cells as an image of one pixel each, painted once per answer; the contour per PM floor. */
  image: HTMLCanvasElement | null;
  contour: { floor: number; segments: Segment[] } | null;
}

const isFrequency = (name: string) => name.endsWith("_rad_s");

export class DesignMapPanel {
  readonly container: HTMLElement;
  private readonly axisControls: AxisControls[];
  private readonly second: HTMLInputElement;
  private readonly controller: HTMLSelectElement;
  private readonly metric: HTMLSelectElement;
  private readonly pmFloor: HTMLInputElement;
  private readonly duration: HTMLInputElement;
  private readonly startButton: HTMLButtonElement;
  private readonly progress: HTMLProgressElement;
  private readonly status: HTMLElement;
  private readonly error: HTMLElement;
  private readonly plot: HTMLElement;
  private readonly canvas: HTMLCanvasElement;
  private readonly hover: HTMLElement;
  private readonly scaleMin: HTMLElement;
  private readonly scaleMax: HTMLElement;
  private readonly scaleTitle: HTMLElement;
  private readonly axes: AxisSpec[];
  private units: DesignState["units"];
  private job: { id: string; abort: AbortController; metric: MapMetric; axes: AxisSpec[]; pmFloorDeg: number } | null =
    null;
  private drawn: DrawnMap | null = null;
  private markerKey = "";
  private frame = 0;

  constructor(parent: HTMLElement, private readonly store: DesignStore, private readonly spec: DesignSpec,
    controllers: { id: string; name: string }[], private readonly ctx: DesignMapContext) {
    const design = store.state;
    this.units = design.units;
    const numeric = Object.entries(spec.params).filter(([name, p]) => name !== "normalize" && p.min !== null &&
      p.max !== null).map(([name]) => name);
    const value = (name: string) => Number(design.params[name] ?? spec.params[name].value);
    this.axes = [
      defaultAxis("w_r_rad_s", value("w_r_rad_s"), this.bounds("w_r_rad_s"), 25),
      defaultAxis("gamma", value("gamma"), this.bounds("gamma"), 21),
    ];
    this.axisControls = [0, 1].map((k) => {
      const name = el("select", { "data-map-axis": k, "data-map-field": "name", "aria-label": `parameter ${k + 1}` },
        ...numeric.map((n) => el("option", { value: n }, this.label(n))));
      const number = (field: string, title: string) => el("input", { type: "number", step: "any",
        "data-map-axis": k, "data-map-field": field, "aria-label": `${title} of parameter ${k + 1}`, class: "map-num" });
      const min = number("min", "start"), max = number("max", "end");
      const points = el("input", { type: "number", min: 1, max: MAX_AXIS_POINTS, step: 1, "data-map-axis": k,
        "data-map-field": "points", "aria-label": `points of parameter ${k + 1}`, class: "map-num map-points" });
      const scale = el("select", { "data-map-axis": k, "data-map-field": "scale", "aria-label": `scale ${k + 1}` },
        el("option", { value: "log" }, "log"), el("option", { value: "linear" }, "linear"));
      const unit = el("span", { class: "hint", "data-map-unit": k });
      const row = el("div", { class: "map-axis", "data-map-axis-row": k },
        el("span", { class: "map-axis-title" }, k === 0 ? "rows (y)" : "columns (x)"), name,
        el("span", { class: "hint" }, "from"), min, el("span", { class: "hint" }, "to"), max, unit, points,
        el("span", { class: "hint" }, "points"), scale);
      const controls = { name, min, max, points, scale, row };
      name.addEventListener("change", () => {
        this.axes[k] = defaultAxis(name.value, value(name.value), this.bounds(name.value), this.axes[k].points);
        this.showAxis(k);
      });
      for (const input of [min, max, points]) input.addEventListener("change", () => this.readAxis(k));
      scale.addEventListener("change", () => this.readAxis(k));
      return controls;
    });
    this.second = el("input", { type: "checkbox", "data-map-axis": 1, "data-map-field": "on", checked: true });
    this.second.addEventListener("change", () => this.showSecond());
    this.controller = el("select", { "data-map": "controller", "aria-label": "controller" },
      ...controllers.map((c) => el("option", { value: c.id }, c.name)));
    this.controller.value = controllers.some((c) => c.id === "cglp_pi2d") ? "cglp_pi2d" : controllers[0].id;
    this.metric = el("select", { "data-map": "metric", "aria-label": "metric" },
      ...Object.entries(MAP_METRICS).map(([key, m]) => el("option", { value: key },
        m.unit ? `${m.label} (${m.unit})` : m.label)));
    this.pmFloor = el("input", { type: "number", step: "any", value: 25, "data-map": "pm_floor_deg", class: "map-num",
      "aria-label": "PM floor (°)" });
    this.pmFloor.addEventListener("change", () => this.redraw());
    this.duration = el("input", { type: "number", step: "any", min: 0.1, max: 60, value: 2, "data-map": "duration_s",
      class: "map-num", "aria-label": "simulated duration (s)" });
    this.startButton = el("button", { type: "button", "data-action": "map-start" }, "draw map");
    this.startButton.addEventListener("click", () => (this.job ? void this.cancel() : void this.start()));
    this.progress = el("progress", { max: 1, value: 0, "data-map": "progress" });
    this.status = el("span", { class: "hint", role: "status", "data-map-status": "" }, "not drawn yet");
    this.error = el("div", { class: "param-error", role: "alert", "data-error-for": "map", hidden: true });
    this.canvas = el("canvas", { class: "map-canvas", "data-map-canvas": "", width: CANVAS.width,
      height: CANVAS.height, "data-drawn": "false", "data-plot-left": BOX.left, "data-plot-top": BOX.top,
      "data-plot-width": BOX.width, "data-plot-height": BOX.height, "aria-label": "design map" });
    this.canvas.style.width = `${CANVAS.width}px`;
    this.canvas.style.height = `${CANVAS.height}px`;
    this.canvas.addEventListener("mousemove", (event) => this.onHover(event));
    this.canvas.addEventListener("mouseleave", () => this.onHover(null));
    this.canvas.addEventListener("click", (event) => this.onClick(event));
    this.hover = el("div", { class: "chart-caption", "data-map-hover": "" }, "hover a cell for its values; click to apply it");
    this.scaleMin = el("span", { "data-map-scale": "min" });
    this.scaleMax = el("span", { "data-map-scale": "max" });
    this.scaleTitle = el("span", { class: "hint", "data-map-scale": "title" });
    this.plot = el("div", { class: "map-plot", "data-chart": "design-map" }, this.canvas,
      el("div", { class: "map-scale" }, this.scaleMin, el("span", { class: "map-gradient" }), this.scaleMax,
        this.scaleTitle),
      el("div", { class: "hint map-legend" }, "white line: PM = the floor; ◎ the current design; grey: undefined"),
      this.hover);
    this.container = el("div", { class: "map-panel", "data-panel": "design-map" },
      el("p", { class: "hint" }, "A preset's metric over one or two of its parameters (the others as set), " +
        "computed in the background on the server's process pool or Dask cluster."),
      el("div", { class: "map-fields" },
        el("label", {}, "controller ", this.controller),
        el("label", {}, "metric ", this.metric),
        el("label", {}, "PM floor (°) ", this.pmFloor),
        el("label", {}, "simulated (s) ", this.duration)),
      this.axisControls[0].row,
      el("label", { class: "map-second" }, this.second, " second parameter"),
      this.axisControls[1].row,
      el("div", { class: "row-buttons" }, this.startButton, this.progress, this.status),
      this.error, this.plot);
    parent.append(this.container);
    this.showAxis(0);
    this.showAxis(1);
    this.drawEmpty();
  }

  private bounds(name: string): [number, number] {
    const p = this.spec.params[name];
    return [p.min ?? -Infinity, p.max ?? Infinity];
  }

  private label(name: string): string {
    return (this.spec.params[name]?.label ?? name).split(",")[0];
  }

  private toDisplay(name: string, v: number): number {
    return isFrequency(name) ? radSToDisplay(v, this.units) : v;
  }

  private fromDisplay(name: string, v: number): number {
    return isFrequency(name) ? displayToRadS(v, this.units) : v;
  }

  private showAxis(k: number): void {
    const a = this.axes[k], c = this.axisControls[k];
    setProp(c.name, "value", a.name);
    setProp(c.min, "value", String(Number(this.toDisplay(a.name, a.min).toPrecision(6))));
    setProp(c.max, "value", String(Number(this.toDisplay(a.name, a.max).toPrecision(6))));
    setProp(c.points, "value", String(a.points));
    setProp(c.scale, "value", a.scale);
    const unit = isFrequency(a.name) ? unitLabel(this.units) : this.spec.params[a.name]?.unit ?? "";
    setText(c.row.querySelector<HTMLElement>("[data-map-unit]")!, unit);
  }

  private readAxis(k: number): void {
    const c = this.axisControls[k], name = c.name.value;
    this.axes[k] = { name, min: this.fromDisplay(name, Number(c.min.value)), max: this.fromDisplay(name, Number(c.max.value)),
      points: Number(c.points.value), scale: c.scale.value === "log" ? "log" : "linear" };
  }

  private showSecond(): void {
    setHidden(this.axisControls[1].row, !this.second.checked);
    const title = this.axisControls[0].row.querySelector<HTMLElement>(".map-axis-title");
    if (title) setText(title, this.second.checked ? "rows (y)" : "along x");
  }

  private activeAxes(): AxisSpec[] {
    return this.second.checked ? [this.axes[0], this.axes[1]] : [this.axes[0]];
  }

  /** Why the map cannot be drawn as set, in the UI's words, or null. */
  private problem(metric: MapMetric): string | null {
    const axes = this.activeAxes();
    if (axes.length === 2 && axes[0].name === axes[1].name) return "the two parameters must differ";
    for (const a of axes) {
      const p = axisProblem({ ...a, min: this.toDisplay(a.name, a.min), max: this.toDisplay(a.name, a.max) },
        this.bounds(a.name).map((b) => this.toDisplay(a.name, b)) as [number, number], this.label(a.name));
      if (p) return p;
    }
    if (MAP_METRICS[metric].simulated && !plantSupportsTimeDomain(this.store.state.plant)) {
      return `the simulated metrics simulate the loop: ${FRF_NO_TIME_MODEL}`;
    }
    const d = Number(this.duration.value);
    if (MAP_METRICS[metric].simulated && !(d >= 0.1 && d <= 60)) return "simulated duration must be 0.1 s to 60 s";
    return null;
  }

  private async start(): Promise<void> {
    this.readAxis(0);
    this.readAxis(1);
    const metric = this.metric.value as MapMetric;
    const problem = this.problem(metric);
    this.showError(problem);
    if (problem) return;
    const axes = this.activeAxes().map((a) => ({ ...a }));
    const grid = Object.fromEntries(axes.map((a) => [a.name, { min: a.min, max: a.max, points: a.points,
      scale: a.scale }]));
    const metrics: SweepRequest["metrics"] = metric === "pm_deg" ? ["pm_deg"] : [metric, "pm_deg"];
    const abort = new AbortController();
    const request = this.ctx.request(this.controller.value, grid, metrics, Number(this.duration.value));
    this.ctx.onBusy(true);
    setText(this.startButton, "cancel");
    setAttr(this.container, "data-busy", "");
    this.container.removeAttribute("data-done");
    try {
      const started = await this.ctx.start(request, abort.signal);
      this.job = { id: started.job_id, abort, metric, axes, pmFloorDeg: Number(this.pmFloor.value) };
      setText(this.status, `running: ${started.cells.toLocaleString("en")} cells`);
      setProp(this.progress, "value", 0);
      await this.pollUntilStopped(this.job.id, abort.signal);
    } catch (error) {
      if (!abort.signal.aborted) this.showError(describeError(error));
      this.finish(null);
    }
  }

  private async pollUntilStopped(jobId: string, signal: AbortSignal): Promise<void> {
    for (;;) {
      await new Promise((resolve) => setTimeout(resolve, MAP_POLL_MS));
      if (signal.aborted || this.job?.id !== jobId) return;
      const status = await this.ctx.poll(jobId, signal);
      setProp(this.progress, "value", status.progress);
      if (status.status === "running") {
        setText(this.status, `running: ${status.cells_done.toLocaleString("en")} of ` +
          `${status.cells.toLocaleString("en")} cells on ${status.where}`);
        continue;
      }
      this.finish(status);
      return;
    }
  }

  private async cancel(): Promise<void> {
    const job = this.job;
    if (!job) return;
    try {
      this.finish(await this.ctx.cancel(job.id));
    } catch (error) {
      this.showError(describeError(error));
      this.finish(null);
    }
  }

  private finish(status: SweepStatus | null): void {
    const job = this.job;
    this.job = null;
    job?.abort.abort();
    this.ctx.onBusy(false);
    setText(this.startButton, "draw map");
    this.container.removeAttribute("data-busy");
    if (status === null || job === null) return;
    setAttr(this.container, "data-done", status.status);
    if (status.status === "error" && status.error) this.showError(status.error.msg);
    if (!status.result) return;
    const n = job.axes.length;
    const rows = asRows(status.result[job.metric] ?? [], n);
    const pm = status.result.pm_deg ? asRows(status.result.pm_deg, n) : null;
    const values = status.axes.map((a) => a.values);
    this.drawn = { status, metric: job.metric, rows, pm, range: colourRange(rows), axes: job.axes, values,
      pmFloorDeg: job.pmFloorDeg, image: null, contour: null };
    const done = `${status.cells_done.toLocaleString("en")} of ${status.cells.toLocaleString("en")} cells`;
    setText(this.status, status.status === "done"
      ? `${done} in ${status.elapsed_s.toFixed(1)} s on ${status.where}`
      : status.status === "cancelled" ? `cancelled: ${done}` : `stopped: ${done}`);
    this.redraw();
  }

  private showError(text: string | null): void {
    setHidden(this.error, text === null);
    setText(this.error, text ?? "");
  }

  /** The design changed: move the marker (and the units of the inputs) when it moved. */
  refresh(design: DesignState): void {
    if (design.units !== this.units) {
      this.units = design.units;
      this.showAxis(0);
      this.showAxis(1);
    }
    const d = this.drawn;
    if (!d) return;
    const key = d.axes.map((a) => String(design.params[a.name])).join(",") + design.units;
    if (key === this.markerKey) return;
    this.markerKey = key;
    if (!this.frame) this.frame = requestAnimationFrame(() => { this.frame = 0; this.redraw(); });
  }

  private drawEmpty(): void {
    const g = this.canvas.getContext("2d");
    if (!g) return;
    g.clearRect(0, 0, CANVAS.width, CANVAS.height);
    g.strokeStyle = "#bbb";
    g.strokeRect(BOX.left, BOX.top, BOX.width, BOX.height);
  }

  private redraw(): void {
    const d = this.drawn;
    const g = this.canvas.getContext("2d");
    if (!d || !g) return;
    const ny = d.rows.length, nx = d.rows[0]?.length ?? 0;
    g.clearRect(0, 0, CANVAS.width, CANVAS.height);
    d.image ??= this.paintCells(d, ny, nx);
    g.imageSmoothingEnabled = false;
    g.drawImage(d.image, BOX.left, BOX.top, BOX.width, BOX.height);
    // the PM floor's contour
    const floor = Number(this.pmFloor.value);
    if (d.contour?.floor !== floor) {
      d.contour = { floor, segments: d.pm && Number.isFinite(floor) ? contourSegments(d.pm, floor) : [] };
    }
    const segments = d.contour.segments;
    g.strokeStyle = "#ffffff";
    g.lineWidth = 2;
    g.beginPath();
    for (const s of segments) {
      const a = cellToPixel(s.x0, s.y0, BOX, ny, nx), b = cellToPixel(s.x1, s.y1, BOX, ny, nx);
      g.moveTo(a.px, a.py);
      g.lineTo(b.px, b.py);
    }
    g.stroke();
    this.drawAxes(g, d, ny, nx);
    const marker = this.markerCell(d);
    if (marker) {
      const p = cellToPixel(marker.x, marker.y, BOX, ny, nx);
      g.lineWidth = 2;
      g.strokeStyle = "#000";
      g.beginPath();
      g.arc(p.px, p.py, 7, 0, 2 * Math.PI);
      g.stroke();
      g.strokeStyle = "#ff3030";
      g.beginPath();
      g.arc(p.px, p.py, 4, 0, 2 * Math.PI);
      g.stroke();
    }
    setAttr(this.canvas, "data-drawn", "true");
    setAttr(this.canvas, "data-rows", String(ny));
    setAttr(this.canvas, "data-cols", String(nx));
    setAttr(this.canvas, "data-cells", String(nx * ny));
    setAttr(this.canvas, "data-metric", d.metric);
    setAttr(this.canvas, "data-contour-segments", String(segments.length));
    setAttr(this.canvas, "data-marker", marker ? `${marker.x.toFixed(3)},${marker.y.toFixed(3)}` : "off");
    const unit = MAP_METRICS[d.metric].unit;
    setText(this.scaleMin, d.range ? `${formatNumber(d.range.min, 4)} ${unit}`.trim() : "—");
    setText(this.scaleMax, d.range ? `${formatNumber(d.range.max, 4)} ${unit}`.trim() : "—");
    setText(this.scaleTitle, MAP_METRICS[d.metric].label);
  }

  private paintCells(d: DrawnMap, ny: number, nx: number): HTMLCanvasElement {
    const image = new ImageData(Math.max(1, nx), Math.max(1, ny));
    const range = d.range ?? { min: 0, max: 1 };
    for (let j = 0; j < ny; j++) {
      for (let i = 0; i < nx; i++) {
        const [r, gr, b] = colourOf(d.rows[j][i], range);
        const o = ((ny - 1 - j) * nx + i) * 4; // row 0 at the bottom
        image.data[o] = r;
        image.data[o + 1] = gr;
        image.data[o + 2] = b;
        image.data[o + 3] = 255;
      }
    }
    const cells = document.createElement("canvas");
    cells.width = image.width;
    cells.height = image.height;
    cells.getContext("2d")?.putImageData(image, 0, 0);
    return cells;
  }

  /** The current design's cell coordinates on the drawn map, or null when it lies off the map. */
  private markerCell(d: DrawnMap): { x: number; y: number } | null {
    const params = this.store.state.params;
    const pos = d.axes.map((a, k) => cellCoordinate(Number(params[a.name]), d.values[k], a.scale));
    if (pos.some((p) => p === null)) return null;
    return d.axes.length === 2 ? { x: pos[1]!, y: pos[0]! } : { x: pos[0]!, y: 0 };
  }

  private drawAxes(g: CanvasRenderingContext2D, d: DrawnMap, ny: number, nx: number): void {
    g.fillStyle = "#333";
    g.font = "11px sans-serif";
    const xAxis = d.axes.length === 2 ? 1 : 0;
    const xs = d.values[xAxis];
    const name = (k: number) => d.axes[k].name;
    const text = (k: number, v: number) => formatNumber(this.toDisplay(name(k), v), 3);
    g.textAlign = "center";
    for (const i of [0, Math.floor((nx - 1) / 2), nx - 1]) {
      const p = cellToPixel(i, 0, BOX, ny, nx);
      g.fillText(text(xAxis, xs[i]), p.px, BOX.top + BOX.height + 14);
    }
    const unitOf = (k: number) => isFrequency(name(k)) ? ` (${unitLabel(this.units)})` : "";
    g.fillText(this.label(name(xAxis)) + unitOf(xAxis), BOX.left + BOX.width / 2, BOX.top + BOX.height + 32);
    if (d.axes.length === 2) {
      g.textAlign = "right";
      for (const j of [0, Math.floor((ny - 1) / 2), ny - 1]) {
        const p = cellToPixel(0, j, BOX, ny, nx);
        g.fillText(text(0, d.values[0][j]), BOX.left - 6, p.py + 4);
      }
      g.save();
      g.translate(14, BOX.top + BOX.height / 2);
      g.rotate(-Math.PI / 2);
      g.textAlign = "center";
      g.fillText(this.label(name(0)) + unitOf(0), 0, 0);
      g.restore();
    }
  }

  private cellAt(event: MouseEvent): { row: number; col: number } | null {
    const d = this.drawn;
    if (!d) return null;
    const rect = this.canvas.getBoundingClientRect();
    return hitTest(event.clientX - rect.left, event.clientY - rect.top, BOX, d.rows.length, d.rows[0]?.length ?? 0);
  }

  /** The parameter values of a cell (axis name → value, rad/s for frequencies). */
  private cellParams(d: DrawnMap, cell: { row: number; col: number }): Record<string, number> {
    if (d.axes.length === 1) return { [d.axes[0].name]: d.values[0][cell.col] };
    return { [d.axes[0].name]: d.values[0][cell.row], [d.axes[1].name]: d.values[1][cell.col] };
  }

  private onHover(event: MouseEvent | null): void {
    const d = this.drawn;
    const cell = event ? this.cellAt(event) : null;
    if (!d || !cell) {
      setText(this.hover, "hover a cell for its values; click to apply it");
      this.hover.removeAttribute("data-row");
      return;
    }
    const params = Object.entries(this.cellParams(d, cell)).map(([n, v]) =>
      `${this.label(n)} = ${formatNumber(this.toDisplay(n, v), 4)}${isFrequency(n) ? ` ${unitLabel(this.units)}` : ""}`);
    const value = d.rows[cell.row][cell.col];
    const unit = MAP_METRICS[d.metric].unit;
    const shown = value === null ? (d.metric === "gm_db" ? "∞ or undefined" : "undefined") : `${formatNumber(value, 4)} ${unit}`;
    const pm = d.pm && d.metric !== "pm_deg" ? d.pm[cell.row][cell.col] : null;
    setText(this.hover, `${params.join(", ")}: ${MAP_METRICS[d.metric].label} ${shown}`.trim() +
      (pm !== null ? `; PM ${formatNumber(pm, 4)}°` : ""));
    setAttr(this.hover, "data-row", String(cell.row));
    setAttr(this.hover, "data-col", String(cell.col));
  }

  private onClick(event: MouseEvent): void {
    const d = this.drawn;
    const cell = this.cellAt(event);
    if (!d || !cell) return;
    const values = Object.fromEntries(Object.entries(this.cellParams(d, cell)).map(([n, v]) => {
      const [lo, hi] = this.bounds(n);
      return [n, Math.min(hi, Math.max(lo, Number(v.toPrecision(6))))];
    }));
    this.store.update({ params: { ...this.store.state.params, ...values } });
    setAttr(this.container, "data-applied", Object.entries(values).map(([n, v]) => `${n}=${v}`).join(","));
  }
}
