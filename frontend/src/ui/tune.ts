// "Tune CgLp for the vibration spectrum": POST /api/tune starts a background job on the server, polled every
// 500 ms at GET /api/tune/{id} and cancelled with DELETE /api/tune/{id}; the tried designs (ω_r, γ) are drawn as a
// scatter while it runs, the best feasible design is compared with the current one (baseline), the server's
// reasons say why the best is what it is, and "apply best" writes ω_r and γ into the design.

import uPlot from "uplot";
import { ApiError, describeError, parseErrorBody } from "../api";
import { formatNumber, radSToDisplay, unitLabel } from "../numeric";
import type { DesignSpec, DesignState, ParamValue } from "../state";
import type { DesignStore } from "../store";
import {
  fieldLabel, parseTuneField, sameParamsExceptTuned, scatterData, TUNE_FIELDS, tunedValues, tuneIssueText, tuneSummary,
  type ScatterData, type TuneField,
} from "../tune";
import type { TunePoint, TuneRequest, TuneStarted, TuneStatus } from "../types";
import { ChartCard } from "./chartcard";
import { el, uniqueId, setProp, setText, setHidden } from "./dom";
import "./tools.css";

export const TUNE_POLL_MS = 500;

export interface TuneContext {
  /** The request for the current design (plant, params, band) with the form's values. */
  request(form: Record<TuneField, number>): TuneRequest;
  /** Why tuning is not possible for the current design (e.g. FRF plant), or null. */
  unavailable(): string | null;
  plantKey(): string;
  start(request: TuneRequest, signal: AbortSignal): Promise<TuneStarted>;
  poll(jobId: string, signal: AbortSignal): Promise<TuneStatus>;
  /** Stop the job on the server; resolves with its state once stopped. */
  cancel(jobId: string): Promise<TuneStatus>;
  onBusy(busy: boolean): void;
}

/** DELETE /api/tune/{id}: the server stops the job at its next evaluation and answers with its state. */
export async function cancelTuneJob(jobId: string): Promise<TuneStatus> {
  const response = await fetch(`api/tune/${encodeURIComponent(jobId)}`, { method: "DELETE" });
  const text = await response.text();
  if (!response.ok) throw new ApiError(response.status, parseErrorBody(response.status, text));
  return JSON.parse(text) as TuneStatus;
}

interface TuneRun {
  params: Record<string, ParamValue>;
  plantKey: string;
  status: TuneStatus | null;
}

const COLOURS = { feasible: "#2ca02c", infeasible: "#9a9a9a", best: "#ff7f0e", baseline: "#0b5fff" };

/** Scatter of the tried designs: x = ω_r (log), y = γ, one point series per kind (no lines). */
class TuneScatter extends ChartCard {
  private data: ScatterData | null = null;
  private xLabel = "";
  readonly hover: HTMLElement;

  constructor(parent: HTMLElement, private readonly onHover: (point: TunePoint | null) => void) {
    super(parent, { key: "tune-scatter", title: "Tried designs: ω_r vs γ", heightPx: 260 });
    this.hover = el("div", { class: "chart-caption", "data-tune-hover": "" }, "hover a point for its rms and PM");
    this.card.append(this.hover);
    this.card.dataset.points = "0";
  }

  render(data: ScatterData, xLabel: string): void {
    this.data = data;
    const aligned = [data.x, data.feasible, data.infeasible, data.best, data.baseline] as uPlot.AlignedData;
    if (this.plot && this.xLabel === xLabel) {
      this.plot.setData(aligned);
    } else {
      this.destroyPlot();
      this.xLabel = xLabel;
      this.plot = new uPlot(this.buildOptions(xLabel), aligned, this.host);
    }
    this.card.dataset.points = String(data.points.length);
    this.setMessage(data.points.length ? null : "no design tried yet");
  }

  protected drawOverCurves(): void {}

  clear(): void {
    this.destroyPlot();
    this.data = null;
    this.card.dataset.points = "0";
  }

  protected legendEntries() {
    return [
      { label: "feasible", colour: COLOURS.feasible }, { label: "infeasible", colour: COLOURS.infeasible },
      { label: "best", colour: COLOURS.best }, { label: "baseline", colour: COLOURS.baseline },
    ];
  }

  private buildOptions(xLabel: string): uPlot.Options {
    const font = "11px system-ui, sans-serif";
    const grid = { stroke: "#e4e4e4", width: 1 };
    const pointSeries = (label: string, colour: string, size: number, fill: string, width = 1.5): uPlot.Series => ({
      label, stroke: colour, fill: undefined, paths: () => null, spanGaps: false,
      points: { show: true, size, width, stroke: colour, fill },
      value: (_u, value) => (value === null ? "—" : formatNumber(value, 3)),
    });
    const logTicks = (_u: uPlot, splits: number[]) => splits.map((value) => {
      const exponent = Math.log10(value);
      return Math.abs(exponent - Math.round(exponent)) < 1e-9 ? formatNumber(value, 3) : "";
    });
    return {
      width: this.width(),
      height: this.options.heightPx,
      legend: { show: true, live: false },
      cursor: { drag: { x: false, y: false }, points: { show: false } },
      scales: {
        x: { time: false, distr: 3, log: 10 },
        y: { range: (_u, min, max) => {
          const low = Math.min(min ?? 0, 0);
          const high = Math.max(max ?? 1, low + 0.1);
          const pad = 0.08 * (high - low);
          return [low - pad, high + pad];
        } },
      },
      axes: [
        { label: xLabel, font, labelFont: font, grid, ticks: grid, values: logTicks, size: 36, labelSize: 16 },
        { label: "γ", font, labelFont: font, grid, ticks: grid, size: 44, labelSize: 16,
          values: (_u, splits) => splits.map((v) => formatNumber(v, 3)) },
      ],
      series: [
        { label: xLabel, value: (_u, value) => formatNumber(value, 4) },
        pointSeries("feasible (PM ≥ floor)", COLOURS.feasible, 8, COLOURS.feasible),
        pointSeries("infeasible", COLOURS.infeasible, 7, "#ffffff"),
        pointSeries("best", COLOURS.best, 16, "rgba(255,127,14,0.15)", 3),
        pointSeries("baseline (current design)", COLOURS.baseline, 12, "rgba(11,95,255,0.1)", 2),
      ],
      hooks: {
        setCursor: [(u) => {
          const index = u.cursor.idx;
          this.onHover(index === null || index === undefined || !this.data ? null : this.data.points[index] ?? null);
        }],
      },
    };
  }
}

export class TunePanel {
  readonly container: HTMLElement;
  private readonly inputs = new Map<TuneField, HTMLInputElement>();
  private readonly fieldErrors = new Map<TuneField, HTMLElement>();
  private readonly startButton: HTMLButtonElement;
  private readonly applyButton: HTMLButtonElement;
  private readonly progress: HTMLProgressElement;
  private readonly status: HTMLElement;
  private readonly error: HTMLElement;
  private readonly message: HTMLElement;
  private readonly reasons: HTMLElement;
  private readonly scatter: TuneScatter;
  private readonly results: HTMLTableElement;
  private readonly cells: Record<"best" | "baseline", Record<keyof TunePoint, HTMLElement>>;
  private readonly wrHeader: HTMLElement;
  private readonly bestHeader = el("th", { scope: "col", "data-tune-best-header": "" }, "best");
  private run: TuneRun | null = null;
  private abort: AbortController | null = null;
  private jobId: string | null = null;
  private cancelling: Promise<TuneStatus> | null = null;
  private design: DesignState;

  constructor(
    parent: HTMLElement,
    private readonly store: DesignStore,
    private readonly spec: DesignSpec,
    private readonly context: TuneContext,
  ) {
    this.design = store.state;
    const fields = el("div", { class: "tune-fields" });
    for (const field of TUNE_FIELDS) {
      const id = uniqueId(`tune-${field.name}`);
      const input = el("input", { type: "number", id, step: field.step, value: field.value, title: field.title,
        "data-tune-input": field.name });
      const error = el("div", { class: "param-error", role: "alert", "data-error-for": `tune-${field.name}`, hidden: true });
      input.addEventListener("input", () => this.setFieldError(field.name, null));
      input.addEventListener("keydown", (event) => {
        if (event.key === "Enter" && !this.abort) void this.start();
      });
      this.inputs.set(field.name, input);
      this.fieldErrors.set(field.name, error);
      fields.append(el("div", { class: "tune-field", "data-tune-field": field.name },
        el("label", { for: id, title: field.title }, fieldLabel(field)), input, error));
    }
    this.startButton = el("button", { type: "button", "data-action": "tune-start" }, "start tuning");
    this.startButton.addEventListener("click", () => (this.abort ? this.stop() : void this.start()));
    this.applyButton = el("button", { type: "button", "data-action": "tune-apply", disabled: true,
      title: "Set ω_r and γ of the best feasible design" }, "apply best");
    this.applyButton.addEventListener("click", () => this.apply());
    this.progress = el("progress", { max: 1, value: 0, "data-tune": "progress", "aria-label": "tuning progress" });
    this.status = el("span", { class: "hint", role: "status", "data-tune-status": "" }, "not run yet");
    this.error = el("div", { class: "param-error", role: "alert", "data-error-for": "tune", hidden: true });
    this.message = el("div", { class: "hint", "data-tune-message": "" });
    this.reasons = el("ul", { class: "tune-reasons", "data-tune-reasons": "", hidden: true });

    const resultCell = (kind: "best" | "baseline", key: keyof TunePoint) =>
      el("td", kind === "best" ? { "data-tune-result": key } : { "data-tune-baseline": key }, "—");
    const keys: (keyof TunePoint)[] = ["w_r_rad_s", "gamma", "rms", "phase_margin_deg", "feasible"];
    const cellsOf = (kind: "best" | "baseline") =>
      Object.fromEntries(keys.map((k) => [k, resultCell(kind, k)])) as unknown as Record<keyof TunePoint, HTMLElement>;
    this.cells = { best: cellsOf("best"), baseline: cellsOf("baseline") };
    this.wrHeader = el("th", { scope: "row" }, "ω_r (Hz)");
    const row = (header: HTMLElement, key: keyof TunePoint) => el("tr", {}, header, this.cells.best[key], this.cells.baseline[key]);
    this.results = el("table", { class: "data-table tune-results", "data-table": "tune" },
      el("caption", {}, "Best feasible design vs the current one"),
      el("thead", {}, el("tr", {}, el("th", { scope: "col" }, ""), this.bestHeader,
        el("th", { scope: "col", title: "the design the tuning started from" }, "baseline"))),
      el("tbody", {},
        row(this.wrHeader, "w_r_rad_s"), row(el("th", { scope: "row" }, "γ"), "gamma"),
        row(el("th", { scope: "row", title: "rms of the simulated error for the noise" }, "error rms (µm)"), "rms"),
        row(el("th", { scope: "row", title: "DF phase margin of CgLp-PI²D" }, "PM (°)"), "phase_margin_deg"),
        row(el("th", { scope: "row" }, "feasible"), "feasible")));

    const chartHost = el("div", { class: "tune-chart" });
    this.container = el("div", { class: "tune-panel", "data-panel": "tune" },
      el("p", { class: "hint" }, "Differential evolution over ω_r and γ of CgLp-PI²D (the other parameters as set): " +
        "minimise the simulated error rms for band-limited noise at the plant input (the scenario's band) " +
        "subject to a DF phase margin floor. Runs on the server; a few seconds to minutes."),
      fields,
      el("div", { class: "row-buttons" }, this.startButton, this.progress, this.status),
      this.error,
      el("div", { class: "tune-output" }, chartHost,
        el("div", { class: "tune-side" }, this.results, el("div", { class: "row-buttons" }, this.applyButton),
          this.message, this.reasons)));
    parent.append(this.container);
    this.scatter = new TuneScatter(chartHost, (point) => this.showHover(point));
    this.scatter.setMessage("start tuning to see the tried designs");
  }

  private setFieldError(name: TuneField, message: string | null): void {
    const error = this.fieldErrors.get(name)!;
    setHidden(error, message === null);
    setText(error, message ?? "");
    this.inputs.get(name)!.setAttribute("aria-invalid", String(message !== null));
  }

  private setError(message: string | null): void {
    setHidden(this.error, message === null);
    setText(this.error, message ?? "");
  }

  /** A 422 names its field (…pm_floor_deg → that entry); anything else goes under the button. */
  private showIssue(error: unknown): void {
    if (error instanceof ApiError) {
      const general: string[] = [];
      for (const issue of error.issues) {
        const field = TUNE_FIELDS.find((f) => issue.loc.includes(f.name));
        if (field) this.setFieldError(field.name, tuneIssueText(field, issue.msg));
        else general.push(issue.loc.filter((p) => p !== "body").length
          ? `${issue.loc.filter((p) => p !== "body").join(".")}: ${issue.msg}` : issue.msg);
      }
      if (general.length) this.setError(error.status === 429 ? `${general.join("; ")} (HTTP 429)` : general.join("; "));
      return;
    }
    this.setError(describeError(error));
  }

  private readForm(): Record<TuneField, number> | null {
    const form: Partial<Record<TuneField, number>> = {};
    let ok = true;
    for (const field of TUNE_FIELDS) {
      const parsed = parseTuneField(field, this.inputs.get(field.name)!.value);
      if ("error" in parsed) {
        this.setFieldError(field.name, parsed.error);
        ok = false;
      } else {
        this.setFieldError(field.name, null);
        form[field.name] = parsed.value;
      }
    }
    return ok ? (form as Record<TuneField, number>) : null;
  }

  private async start(): Promise<void> {
    this.setError(null);
    const reason = this.context.unavailable();
    if (reason) return this.setError(reason);
    const form = this.readForm();
    if (!form) return;
    const request = this.context.request(form);
    const abort = new AbortController();
    this.abort = abort;
    this.run = { params: { ...request.params }, plantKey: this.context.plantKey(), status: null };
    this.container.setAttribute("data-busy", "");
    this.container.removeAttribute("data-done");
    setText(this.startButton, "cancel");
    this.startButton.title = "Stop the job on the server (at its next design) and keep the best so far";
    this.progress.value = 0;
    setText(this.status, "starting…");
    this.scatter.clear();
    this.scatter.setMessage("waiting for the first designs…");
    this.showReasons([]);
    this.jobId = null;
    this.cancelling = null;
    this.refresh(this.store.state);
    this.context.onBusy(true);
    const started = performance.now();
    try {
      // the start is not aborted by a cancel: the job is then cancelled on the server as soon as its id is known
      const job = await this.context.start(request, new AbortController().signal);
      this.jobId = job.job_id;
      if (abort.signal.aborted) this.stop();
      for (;;) {
        const status = await this.context.poll(job.job_id, abort.signal);
        this.run.status = status;
        this.progress.value = Math.max(0, Math.min(1, status.progress));
        this.draw();
        const seconds = ((performance.now() - started) / 1000).toFixed(0);
        if (status.status === "error") {
          this.showIssue(new ApiError(422, [status.error ?? { loc: [], msg: "tuning failed" }]));
          setText(this.status, `failed after ${seconds} s`);
          break;
        }
        if (status.status === "done" || status.status === "cancelled") {
          this.finished(status, seconds);
          break;
        }
        this.status.textContent = `running… ${Math.round(status.progress * 100)} %, ` +
          `${status.trajectory.length} designs, ${seconds} s`;
        await sleep(TUNE_POLL_MS, abort.signal);
      }
    } catch (error) {
      const aborted = error instanceof DOMException && error.name === "AbortError";
      if (aborted && this.cancelling) {
        try {
          const status = await this.cancelling;
          this.run.status = status;
          this.draw();
          this.finished(status, ((performance.now() - started) / 1000).toFixed(0));
        } catch (cancelError) {
          this.showIssue(cancelError);
          setText(this.status, "cancel failed");
        }
      } else if (aborted) setText(this.status, "cancelled");
      else {
        this.showIssue(error);
        setText(this.status, "failed");
      }
    } finally {
      this.abort = null;
      this.jobId = null;
      this.cancelling = null;
      setText(this.startButton, "start tuning");
      this.startButton.title = "";
      this.container.removeAttribute("data-busy");
      this.context.onBusy(false);
      this.refresh(this.store.state);
    }
  }

  /** Cancel: the server stops the job and answers with its best so far; polling stops at once. */
  private stop(): void {
    if (this.jobId && !this.cancelling) this.cancelling = this.context.cancel(this.jobId);
    setText(this.status, "cancelling…");
    this.abort?.abort();
  }

  /** A stopped job: the summary by the button, the server's reasons under the table. */
  private finished(status: TuneStatus, seconds: string): void {
    if (this.run) this.run.status = status;
    this.progress.value = status.status === "done" ? 1 : this.progress.value;
    setText(this.status, tuneSummary(status, seconds));
    this.container.setAttribute("data-done", status.status);
    this.showReasons(status.reasons);
  }

  private showReasons(reasons: readonly string[]): void {
    this.reasons.replaceChildren(...reasons.map((reason) => el("li", {}, reason)));
    setHidden(this.reasons, reasons.length === 0);
  }

  private draw(): void {
    const status = this.run?.status;
    if (!status) return;
    const units = this.design.units;
    this.scatter.render(scatterData(status.trajectory, status.best, status.baseline, units),
      `ω_r (${unitLabel(units)})`);
    for (const kind of ["best", "baseline"] as const) {
      const point = status[kind];
      const cells = this.cells[kind];
      setText(cells.w_r_rad_s, point ? formatNumber(radSToDisplay(point.w_r_rad_s, units), 5) : "—");
      cells.w_r_rad_s.title = point ? `${formatNumber(point.w_r_rad_s, 6)} rad/s` : "";
      setText(cells.gamma, point ? formatNumber(point.gamma, 4) : "—");
      setText(cells.rms, point ? formatNumber(point.rms, 4) : "—");
      setText(cells.phase_margin_deg, point ? formatNumber(point.phase_margin_deg, 4) : "—");
      setText(cells.feasible, point ? (point.feasible ? "yes" : "no") : "—");
      cells.feasible.classList.toggle("warning", point !== null && !point.feasible);
    }
    setText(this.wrHeader, `ω_r (${unitLabel(units)})`);
    setText(this.bestHeader, status.outcome === "baseline_kept" ? "best (the baseline, kept)" : "best");
  }

  private showHover(point: TunePoint | null): void {
    const units = this.design.units;
    this.scatter.hover.textContent = point
      ? `ω_r ${formatNumber(radSToDisplay(point.w_r_rad_s, units), 4)} ${unitLabel(units)}, γ ${formatNumber(point.gamma, 3)}: ` +
        `rms ${formatNumber(point.rms, 4)} µm, PM ${formatNumber(point.phase_margin_deg, 3)}° ` +
        `(${point.feasible ? "feasible" : "below the PM floor"})`
      : "hover a point for its rms and PM";
  }

  private apply(): void {
    const best = this.run?.status?.best;
    if (!best) return;
    const values = tunedValues(best, this.spec.params);
    this.store.update({ params: { ...this.store.state.params, ...values } });
  }

  /** Units for the plot and table; whether the result still fits (and is already in) the design. */
  refresh(design: DesignState): void {
    const unitsChanged = design.units !== this.design.units;
    this.design = design;
    if (unitsChanged) this.draw();
    const run = this.run;
    const stopped = run?.status?.status === "done" || run?.status?.status === "cancelled";
    const best = stopped && run?.status?.outcome !== "baseline_kept" ? run?.status?.best ?? null : null;
    if (!run || !best) {
      setProp(this.applyButton, "disabled", true);
      setText(this.message, stopped && run?.status?.outcome === "baseline_kept" ? "nothing to apply: the baseline is kept"
        : stopped ? "nothing to apply: no tried design meets the PM floor" : "");
      return;
    }
    const fits = sameParamsExceptTuned(run.params, design.params) && run.plantKey === this.context.plantKey();
    const values = tunedValues(best, this.spec.params);
    const applied = fits && design.params.w_r_rad_s === values.w_r_rad_s && design.params.gamma === values.gamma;
    setProp(this.applyButton, "disabled", !fits || applied);
    setText(this.message, !fits ? "the design changed since this run (other parameters or plant): tune again"
      : applied ? "applied" : "");
  }
}

function sleep(ms: number, signal: AbortSignal): Promise<void> {
  return new Promise((resolve, reject) => {
    if (signal.aborted) return reject(new DOMException("aborted", "AbortError"));
    const timer = setTimeout(() => {
      signal.removeEventListener("abort", onAbort);
      resolve();
    }, ms);
    const onAbort = () => {
      clearTimeout(timer);
      reject(new DOMException("aborted", "AbortError"));
    };
    signal.addEventListener("abort", onAbort, { once: true });
  });
}
