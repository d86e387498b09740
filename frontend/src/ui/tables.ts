// Tables: DF margins per controller, time-domain metrics, and the paper's 60 s vibration matrix.
// Margin rows carry data-controller="<id>", cells data-metric="crossover|pm|gm|peak_s|gain_scale|stability".

import { controllerStyle } from "../controllers";
import { formatNumber, freqHzToDisplay, unitLabel } from "../numeric";
import type { DesignState } from "../state";
import type { StabilityView } from "../session/stability";
import type { AnalyzeResult, PresetController, SimulationResult, TableCell } from "../types";
import { el, setAttr, setHidden, setText } from "./dom";

function controllerCell(id: string, index: number, name: string): HTMLTableCellElement {
  const style = controllerStyle(id, index, name);
  const swatch = el("span", { class: "swatch", "aria-hidden": "true" });
  swatch.style.background = style.colour;
  return el("th", { scope: "row" }, swatch, style.name);
}

function badge(kind: "ok" | "muted" | "bad", text: string): HTMLElement {
  return el("span", { class: `badge badge-${kind}` }, text);
}

export class MarginsTable {
  private readonly rows = new Map<string, HTMLTableRowElement>();
  private readonly crossoverHeader: HTMLElement;

  constructor(parent: HTMLElement, private readonly controllers: PresetController[]) {
    this.crossoverHeader = el("th", { scope: "col" }, "crossover (Hz)");
    const head = el("thead", {}, el("tr", {}, el("th", { scope: "col" }, "controller"), this.crossoverHeader,
      el("th", { scope: "col", title: "DF phase margin at the first gain crossover" }, "PM (°)"),
      el("th", { scope: "col", title: "smallest upward DF gain margin (all in the tooltip)" }, "GM (dB)"),
      el("th", { scope: "col", title: "peak of |1/(1+L)|" }, "peak |S| (dB)"),
      el("th", { scope: "col", title: "output scale from bandwidth normalisation" }, "gain scale"),
      el("th", { scope: "col", title: "H_β stability test of the reset loop (POST /api/stability); details in each tooltip" },
        "stability")));
    const body = el("tbody");
    controllers.forEach((controller, index) => {
      const row = el("tr", { "data-controller": controller.id }, controllerCell(controller.id, index, controller.name),
        ...["crossover", "pm", "gm", "peak_s", "gain_scale"].map((metric) => el("td", { "data-metric": metric }, "—")),
        el("td", { "data-metric": "stability", class: "stability" }, "—"));
      this.rows.set(controller.id, row);
      body.append(row);
    });
    parent.append(el("table", { class: "data-table", "data-table": "margins" },
      el("caption", {}, "DF loop margins (describing function of each controller × plant)"), head, body));
  }

  render(results: AnalyzeResult[], design: DesignState): void {
    setText(this.crossoverHeader, `crossover (${unitLabel(design.units)})`);
    for (const controller of this.controllers) {
      const row = this.rows.get(controller.id)!;
      row.toggleAttribute("data-hidden", !design.visible[controller.id]);
      const result = results.find((r) => r.id === controller.id);
      const cell = (metric: string) => row.querySelector<HTMLElement>(`[data-metric="${metric}"]`)!;
      if (!result) {
        for (const metric of ["crossover", "pm", "gm", "peak_s", "gain_scale"]) setText(cell(metric), "—");
        continue;
      }
      const margins = result.margins!; // live answers come with the margins of the last full one (session.ts)
      const first = margins.crossovers[0];
      setText(cell("crossover"), first ? formatNumber(freqHzToDisplay(first.freq_hz, design.units), 4) : "none");
      setText(cell("pm"), first ? formatNumber(first.phase_margin_deg, 4) : "—");
      const extra = margins.crossovers.slice(1);
      setAttr(cell("pm"), "title", extra.length
        ? `${margins.crossovers.length} crossovers: ` + margins.crossovers
          .map((c) => `${formatNumber(c.freq_hz, 4)} Hz → ${formatNumber(c.phase_margin_deg, 4)}°`).join(", ")
        : "");
      // The gain margin that matters is the smallest upward one (how much more gain is tolerated); a loop
      // that is only conditionally stable also has downward (negative) ones, listed in the tooltip.
      const gms = margins.gain_margins;
      const upward = gms.filter((g) => g.gain_margin_db > 0);
      const shown = upward.length
        ? upward.reduce((a, b) => (b.gain_margin_db < a.gain_margin_db ? b : a))
        : gms.reduce<typeof gms[number] | null>((a, b) => (a === null || b.gain_margin_db > a.gain_margin_db ? b : a), null);
      setText(cell("gm"), shown ? formatNumber(shown.gain_margin_db, 4) : "∞");
      setAttr(cell("gm"), "title", gms.length
        ? gms.map((g) => `${formatNumber(g.gain_margin_db, 4)} dB at ${formatNumber(g.freq_hz, 4)} Hz`).join(", ")
        : "no phase crossover");
      setText(cell("peak_s"), formatNumber(margins.peak_sensitivity_db, 4));
      setText(cell("gain_scale"), formatNumber(result.gain_scale, 5));
    }
  }
  /** The stability column: H_β verdict badges (tooltip: test, detail, assumptions) or one message for all rows. */
  renderStability(view: StabilityView): void {
    for (const [id, row] of this.rows) {
      const cell = row.querySelector<HTMLElement>('[data-metric="stability"]')!;
      cell.removeAttribute("data-stale");
      if (view.kind === "pending") {
        cell.replaceChildren("…");
        cell.title = "stability test running";
        cell.dataset.verdict = "";
        continue;
      }
      if (view.kind === "error") {
        cell.replaceChildren(badge("muted", view.text));
        cell.title = view.title;
        cell.dataset.verdict = "error";
        continue;
      }
      const result = view.results.find((r) => r.id === id);
      if (!result) {
        cell.replaceChildren("—");
        cell.title = "";
        cell.dataset.verdict = "";
        continue;
      }
      const certified = result.verdict === "certified";
      const parts: HTMLElement[] = [badge(certified ? "ok" : "muted", certified ? "H_β certified" : "not certified")];
      if (!result.base_linear_stable) parts.push(badge("bad", "base-linear unstable"));
      cell.replaceChildren(...parts);
      cell.dataset.verdict = result.verdict;
      cell.dataset.baseLinearStable = String(result.base_linear_stable);
      cell.title = [`${result.name}: ${result.verdict}`, `test: ${result.test}`, `detail: ${result.detail}`,
        ...(result.beta ? [`β: ${result.beta.map((b) => formatNumber(b, 4)).join(", ")}`] : []),
        "assumptions:", ...result.assumptions.map((a) => `• ${a}`)].join("\n");
    }
  }

  /** Dim the verdicts while they describe an earlier design (a drag, or a test on its way). */
  setStabilityStale(stale: boolean): void {
    for (const row of this.rows.values()) {
      row.querySelector('[data-metric="stability"]')!.toggleAttribute("data-stale", stale);
    }
  }
}

export interface TimeMetrics {
  step?: SimulationResult[];
  sine?: SimulationResult[];
  noise?: SimulationResult[];
}

export class TimeMetricsTable {
  /** One row per controller, built once; render() only rewrites the cells whose text changed. */
  private readonly rows = new Map<string, { row: HTMLTableRowElement; cells: HTMLTableCellElement[]; warning: HTMLTableCellElement }>();

  constructor(parent: HTMLElement, private readonly controllers: PresetController[]) {
    const body = el("tbody");
    const head = el("thead", {}, el("tr", {}, ...["controller", "step overshoot (%)", "rise (ms)", "settling (ms)",
      "sine rms (µm)", "sine max (µm)", "noise rms (µm)", "resets (sine)", ""].map((text) => el("th", { scope: "col" }, text))));
    controllers.forEach((controller, index) => {
      const cells = Array.from({ length: 7 }, () => el("td", {}, "—"));
      const warning = el("td", { class: "warning" });
      const row = el("tr", { "data-controller": controller.id }, controllerCell(controller.id, index, controller.name),
        ...cells, warning);
      this.rows.set(controller.id, { row, cells, warning });
      body.append(row);
    });
    parent.append(el("table", { class: "data-table", "data-table": "time-metrics" },
      el("caption", {}, "Simulated closed loop (steady-state window)"), head, body));
  }

  render(metrics: TimeMetrics, design: DesignState): void {
    for (const controller of this.controllers) {
      const { row, cells, warning } = this.rows.get(controller.id)!;
      setHidden(row, !design.visible[controller.id]);
      const find = (list?: SimulationResult[]) => list?.find((r) => r.id === controller.id);
      const step = find(metrics.step);
      const sine = find(metrics.sine);
      const noise = find(metrics.noise);
      const ms = (value: number | null | undefined) => (value === null || value === undefined ? null : value * 1e3);
      const texts = [
        formatNumber(step?.metrics.overshoot_pct, 3), formatNumber(ms(step?.metrics.rise_time_s), 3),
        formatNumber(ms(step?.metrics.settling_time_s), 3), formatNumber(sine?.metrics.rms, 4),
        formatNumber(sine?.metrics.max, 4), formatNumber(noise?.metrics.rms, 4),
        sine?.metrics.resets === null || sine?.metrics.resets === undefined ? "—" : String(sine.metrics.resets),
      ];
      texts.forEach((text, i) => setText(cells[i], text));
      setText(warning, [step, sine, noise].some((r) => r && !r.stable) ? "unstable" : "");
    }
  }
}

const TABLE_FREQS_HZ = [0.5, 10, 20];
const TABLE_TARGETS = ["reference", "disturbance"] as const;

type VibrationMetric = "rms" | "max" | "rms_ratio";

/** The 60 s vibration matrix of the paper's Table 1: simulated (predicted) next to measured, in 100 nm. */
/** Why a cell's predicted ratio to PID departs more than 3× from the paper's measurement (`flag`), or null. */
export function cellFlag(cell: TableCell | undefined): string | null {
  const flag = cell?.flag;
  return typeof flag === "string" && flag !== "" ? flag : null;
}

export class VibrationTable {
  private readonly table: HTMLTableElement;
  private readonly status: HTMLElement;
  private readonly runButton: HTMLButtonElement;
  private readonly metricSelect: HTMLSelectElement;
  private cells: TableCell[] = [];
  private abort: AbortController | null = null;

  constructor(
    parent: HTMLElement,
    private readonly controllers: PresetController[],
    private readonly run: (signal: AbortSignal) => Promise<TableCell[]>,
  ) {
    this.runButton = el("button", { type: "button", "data-action": "run-table" }, "run 60 s vibration matrix");
    this.runButton.addEventListener("click", () => (this.abort ? this.cancel() : this.start()));
    this.metricSelect = el("select", { "aria-label": "table metric" },
      el("option", { value: "rms" }, "RMS"), el("option", { value: "max" }, "max"),
      el("option", { value: "rms_ratio" }, "RMS / PID"));
    this.metricSelect.addEventListener("change", () => this.draw());
    this.status = el("span", { class: "hint", role: "status", "data-table-status": "" },
      "not run yet (8 controllers × 6 scenarios × 60 s at 10 kHz)");
    this.table = el("table", { class: "data-table vibration", "data-table": "vibration" });
    parent.append(el("div", { class: "row-buttons" }, this.runButton, this.metricSelect, this.status), this.table);
    this.draw();
  }

  private async start(): Promise<void> {
    this.abort = new AbortController();
    setText(this.runButton, "cancel");
    this.table.parentElement?.setAttribute("data-busy", "");
    const started = performance.now();
    const timer = setInterval(() => {
      setText(this.status, `simulating… ${((performance.now() - started) / 1000).toFixed(0)} s`);
    }, 250);
    setText(this.status, "simulating…");
    try {
      this.cells = await this.run(this.abort.signal);
      this.status.textContent = `done in ${((performance.now() - started) / 1000).toFixed(1)} s; units 100 nm ` +
        "(sinusoid amplitudes scaled so PID's simulated RMS equals the measured one)";
      this.draw();
    } catch (error) {
      const aborted = error instanceof DOMException && error.name === "AbortError";
      setText(this.status, aborted ? "cancelled" : `failed: ${(error as Error).message}`);
    } finally {
      clearInterval(timer);
      this.abort = null;
      setText(this.runButton, "run 60 s vibration matrix");
      this.table.parentElement?.removeAttribute("data-busy");
    }
  }

  cancel(): void {
    this.abort?.abort();
  }

  /** The design changed: the matrix no longer describes it. */
  markStale(): void {
    if (this.cells.length) setText(this.status, "the design changed since this run: run again to update");
  }

  private value(cell: TableCell | undefined, source: "predicted" | "measured", metric: VibrationMetric) {
    if (!cell) return null;
    if (metric === "rms") return source === "predicted" ? cell.predicted_rms : cell.measured_rms;
    if (metric === "max") return source === "predicted" ? cell.predicted_max : cell.measured_max;
    return source === "predicted" ? cell.predicted_rms_ratio : cell.measured_rms_ratio;
  }

  private draw(): void {
    const metric = this.metricSelect.value as VibrationMetric;
    const groupRow = el("tr", {}, el("th", { rowspan: 3, scope: "col" }, "controller"),
      ...TABLE_TARGETS.map((target) => el("th", { colspan: 6, scope: "colgroup" },
        target === "reference" ? "reference tracking" : "disturbance rejection")));
    const freqRow = el("tr", {}, ...TABLE_TARGETS.flatMap(() =>
      TABLE_FREQS_HZ.map((freqHz) => el("th", { colspan: 2, scope: "colgroup" }, `${freqHz} Hz`))));
    const sourceRow = el("tr", {}, ...TABLE_TARGETS.flatMap(() => TABLE_FREQS_HZ.flatMap(() =>
      [el("th", { scope: "col", title: "simulated on the plant model" }, "sim"),
        el("th", { scope: "col", title: "measured (paper Table 1)" }, "paper")])));
    const body = el("tbody");
    this.controllers.forEach((controller, index) => {
      const row = el("tr", { "data-controller": controller.id }, controllerCell(controller.id, index, controller.name));
      for (const target of TABLE_TARGETS) {
        for (const freqHz of TABLE_FREQS_HZ) {
          const cell = this.cells.find((c) => c.preset === controller.id && c.target === target &&
            Math.abs(c.freq_hz - freqHz) < 1e-9);
          const digits = metric === "max" ? 3 : 4;
          const unstable = cell?.stable === false;
          const flag = cellFlag(cell);
          const classes = [unstable ? "warning" : "", flag ? "flagged" : ""].filter(Boolean).join(" ");
          row.append(
            el("td", { "data-source": "predicted", "data-target": target, "data-freq-hz": freqHz,
              class: classes || null, "data-flag": flag, title: flag ? `departs from the measurement: ${flag}` : null },
            unstable ? "unstable" : formatNumber(this.value(cell, "predicted", metric), digits)),
            el("td", { "data-source": "measured", "data-target": target, "data-freq-hz": freqHz, class: "measured" },
              formatNumber(this.value(cell, "measured", metric), digits)));
        }
      }
      body.append(row);
    });
    this.table.replaceChildren(
      el("caption", {}, "Vibration matrix, 60 s sinusoids (error in 100 nm): simulation next to the paper's measurement",
        this.cells.some((c) => cellFlag(c)) ? el("div", { class: "hint" }, "Marked ⚑: the predicted ratio to PID " +
          "departs from the measured one by more than 3× (the reason on hover).") : null),
      el("thead", {}, groupRow, freqRow, sourceRow), body);
  }
}
