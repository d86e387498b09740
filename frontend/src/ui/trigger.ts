// The reset-trigger panel: switch the shaped reset of the design's reset controllers on (a first-order lead or lag
// C_s, its corner by slider, entry or the Bode handle), opt controllers out, set a minimum time between resets,
// and ask the server (POST /api/design/trigger) to propose a trigger for a band: resets per period and the error
// peak without and with it, predicted and simulated, and "apply" to put it in the design.

import { ApiError, describeError } from "../api";
import { formatNumber, freqHzToDisplay, displayToFreqHz, logSliderPosition, logSliderValue, unitLabel } from "../numeric";
import type { DesignState } from "../state";
import type { DesignStore } from "../store";
import {
  CORNER_RANGE_HZ, copyTrigger, cornerProblem, describeTrigger, intervalProblem, resetControllers, TRIGGER_KINDS,
  triggerResponse, triggerTf, type TriggerKind, type TriggerState,
} from "../trigger";
import type { DesignTriggerResponse, PresetController, TriggerBandPoint } from "../types";
import type { HandleSpec } from "./handles";
import { el, setAttr, setHidden, setProp, setText } from "./dom";
import "./trigger.css";

const SLIDER_STEPS = 100 * Math.round(Math.log10(CORNER_RANGE_HZ[1] / CORNER_RANGE_HZ[0]));
const RAD_PER_HZ = 2 * Math.PI;
export const DEFAULT_BAND_HZ: [number, number] = [5, 20];

/** The columns of the proposal's table (without and with the trigger): [field, header, title]. */
const COLUMNS: [keyof TriggerBandPoint, string, string][] = [
  ["predicted_resets_before", "pred. before", "predicted resets per period without the trigger (zero crossings of e)"],
  ["predicted_resets_after", "pred. after", "predicted resets per period with it (zero crossings of e_s = C_s e)"],
  ["simulated_resets_before", "sim. before", "simulated closed loop (steady state): resets per period without"],
  ["simulated_resets_after", "sim. after", "simulated closed loop: resets per period with the trigger"],
  ["simulated_peak_db_before", "peak before (dB)", "simulated error peak per unit input, without the trigger"],
  ["simulated_peak_db_after", "peak after (dB)", "simulated error peak per unit input, with the trigger"],
];

export type TriggerProposer = (id: string, bandHz: [number, number], kind: TriggerKind | "auto",
  signal: AbortSignal) => Promise<DesignTriggerResponse>;

export class TriggerPanel {
  readonly section: HTMLElement;
  private readonly kind: HTMLSelectElement;
  private readonly slider: HTMLInputElement;
  private readonly corner: HTMLInputElement;
  private readonly cornerUnit: HTMLElement;
  private readonly interval: HTMLInputElement;
  private readonly applies: Map<string, HTMLInputElement>;
  private readonly summary: HTMLElement;
  private readonly error: HTMLElement;
  private readonly bandLo: HTMLInputElement;
  private readonly bandHi: HTMLInputElement;
  private readonly controller: HTMLSelectElement;
  private readonly searchKind: HTMLSelectElement;
  private readonly proposeButton: HTMLButtonElement;
  private readonly applyButton: HTMLButtonElement;
  private readonly status: HTMLElement;
  private readonly results: HTMLElement;
  private readonly resultCells: Record<"kind" | "corner_hz" | "df_phase_change_deg" | "restores", HTMLElement>;
  private readonly note: HTMLElement;
  private readonly body: HTMLElement;
  private proposal: DesignTriggerResponse | null = null;
  private abort: AbortController | null = null;

  constructor(controllers: readonly PresetController[], private readonly store: DesignStore,
    private readonly propose: TriggerProposer) {
    const resetIds = resetControllers();
    const reset = controllers.filter((c) => resetIds.has(c.id));
    this.kind = el("select", { "data-trigger": "kind", "aria-label": "reset trigger C_s" },
      ...TRIGGER_KINDS.map((kind) => el("option", { value: kind },
        kind === "none" ? "none (reset at e = 0)" : kind === "lead" ? "lead (s/ω_z+1)/(s/10ω_z+1)" : "lag 1/(s/ω_z+1)")));
    this.slider = el("input", { type: "range", min: 0, max: SLIDER_STEPS, step: 1, "data-trigger": "corner_hz",
      "aria-label": "trigger corner" });
    this.corner = el("input", { type: "number", step: "any", "data-trigger": "corner_hz",
      "aria-label": "trigger corner frequency" });
    this.cornerUnit = el("span", { class: "unit" }, "Hz");
    this.interval = el("input", { type: "number", step: "any", min: 0, "data-trigger": "min_reset_interval_ms",
      "aria-label": "minimum time between resets (ms)" });
    this.applies = new Map(reset.map((c) => [c.id, el("input", { type: "checkbox", "data-trigger-apply": c.id,
      "aria-label": `the trigger applies to ${c.name}` })]));
    this.summary = el("div", { class: "hint", "data-trigger-summary": "" });
    this.error = el("div", { class: "param-error", role: "alert", "data-error-for": "trigger", hidden: true });

    this.bandLo = el("input", { type: "number", step: "any", value: String(DEFAULT_BAND_HZ[0]),
      "data-trigger-band": "lo", "aria-label": "band from (Hz)" });
    this.bandHi = el("input", { type: "number", step: "any", value: String(DEFAULT_BAND_HZ[1]),
      "data-trigger-band": "hi", "aria-label": "band to (Hz)" });
    this.controller = el("select", { "data-trigger": "controller", "aria-label": "controller to design for" },
      ...reset.map((c) => el("option", { value: c.id }, c.name)));
    if (reset.some((c) => c.id === "picid")) this.controller.value = "picid";
    this.searchKind = el("select", { "data-trigger": "propose_kind", "aria-label": "kind of trigger to search" },
      el("option", { value: "auto" }, "lead or lag"), el("option", { value: "lead" }, "lead"),
      el("option", { value: "lag" }, "lag"));
    this.proposeButton = el("button", { type: "button", "data-action": "trigger-propose" }, "propose");
    this.applyButton = el("button", { type: "button", "data-action": "trigger-apply", disabled: true,
      title: "Set the proposed kind and corner in the design" }, "apply");
    this.status = el("span", { class: "hint", role: "status", "data-trigger-status": "" });
    this.resultCells = {
      kind: el("td", { "data-trigger-result": "kind" }),
      corner_hz: el("td", { "data-trigger-result": "corner_hz" }),
      df_phase_change_deg: el("td", { "data-trigger-result": "df_phase_change_deg" }),
      restores: el("td", { "data-trigger-result": "restores" }),
    };
    this.body = el("tbody");
    this.note = el("p", { class: "hint trigger-note", "data-trigger-note": "" });
    this.results = el("div", { class: "trigger-results", hidden: true },
      el("table", { class: "data-table" }, el("tbody", {},
        el("tr", {}, el("th", { scope: "row" }, "proposed C_s"), this.resultCells.kind),
        el("tr", {}, el("th", { scope: "row" }, "corner (Hz)"), this.resultCells.corner_hz),
        el("tr", {}, el("th", { scope: "row", title: "∠DF(ω_c) with the trigger minus without" }, "Δ∠DF at ω_c (°)"),
          this.resultCells.df_phase_change_deg),
        el("tr", {}, el("th", { scope: "row" }, "2 resets (pred.)"), this.resultCells.restores))),
      el("table", { class: "data-table trigger-points", "data-table": "trigger-proposal" },
        el("thead", {},
          el("tr", {}, el("th", { scope: "col", rowspan: 2 }, "f (Hz)"),
            el("th", { scope: "colgroup", colspan: 2, title: "zero crossings per period of the predicted e, e_s" },
              "resets, pred."),
            el("th", { scope: "colgroup", colspan: 2, title: "resets per period of the simulated loop" }, "resets, sim."),
            el("th", { scope: "colgroup", colspan: 2, title: "simulated error peak per unit input" }, "peak (dB)")),
          el("tr", {}, ...COLUMNS.map(([key, , title]) =>
            el("th", { scope: "col", title }, key.endsWith("before") ? "off" : "on")))),
        this.body),
      this.note);

    this.bind();
    const title = el("h2", {}, "Reset trigger (shaped reset)");
    this.section = el("section", { class: "panel-section trigger-panel", "aria-label": "Reset trigger",
      "data-panel": "trigger" }, title,
    el("div", { class: "trigger-row" }, el("label", {}, "C_s ", this.kind)),
    el("div", { class: "trigger-row trigger-corner" }, el("span", {}, "corner f_z"), this.slider, this.corner,
      this.cornerUnit),
    el("div", { class: "trigger-row" }, el("label", {}, "min reset interval ", this.interval, " ms")),
    el("div", { class: "trigger-row trigger-applies" }, el("span", {}, "applies to"),
      ...[...this.applies].map(([id, box]) => el("label", {}, box, " ",
        reset.find((c) => c.id === id)?.name ?? id))),
    this.summary, this.error,
    el("h3", {}, "Propose for a band"),
    el("div", { class: "trigger-row" }, this.controller, this.searchKind),
    el("div", { class: "trigger-row" }, el("span", {}, "band"), this.bandLo, el("span", {}, "–"), this.bandHi,
      el("span", { class: "unit" }, "Hz")),
    el("div", { class: "row-buttons" }, this.proposeButton, this.applyButton, this.status),
    this.results);
  }

  private bind(): void {
    const set = (patch: Partial<TriggerState>, live = false) =>
      this.store.update({ trigger: { ...copyTrigger(this.store.state.trigger), ...patch } }, { live });
    this.kind.addEventListener("change", () => set({ kind: this.kind.value as TriggerKind }));
    this.slider.addEventListener("input", () => {
      const hz = logSliderValue(Number(this.slider.value), CORNER_RANGE_HZ[0], CORNER_RANGE_HZ[1], SLIDER_STEPS);
      set({ cornerHz: Number(hz.toPrecision(4)) }, true);
    });
    this.slider.addEventListener("change", () => this.store.commit());
    this.corner.addEventListener("change", () => {
      const hz = displayToFreqHz(Number(this.corner.value), this.store.state.units);
      const problem = this.corner.value.trim() === "" ? "trigger corner must be a number" : cornerProblem(hz);
      this.setError(problem, this.corner);
      if (!problem) set({ cornerHz: hz });
    });
    this.interval.addEventListener("change", () => {
      const seconds = Number(this.interval.value) / 1000;
      const problem = this.interval.value.trim() === "" ? "min reset interval must be a number" :
        intervalProblem(seconds);
      this.setError(problem, this.interval);
      if (!problem) set({ minResetIntervalS: seconds });
    });
    for (const [id, box] of this.applies) {
      box.addEventListener("change", () => {
        const exclude = new Set(this.store.state.trigger.exclude);
        if (box.checked) exclude.delete(id);
        else exclude.add(id);
        set({ exclude: [...this.applies.keys()].filter((other) => exclude.has(other)) });
      });
    }
    this.proposeButton.addEventListener("click", () => (this.abort ? this.abort.abort() : void this.start()));
    this.applyButton.addEventListener("click", () => {
      const p = this.proposal;
      if (p) set({ kind: p.kind, cornerHz: Number(p.corner_hz.toPrecision(6)) });
    });
  }

  private setError(message: string | null, field?: HTMLInputElement): void {
    setHidden(this.error, message === null);
    setText(this.error, message ?? "");
    for (const input of [this.corner, this.interval, this.bandLo, this.bandHi]) {
      const bad = message !== null && input === field;
      setAttr(input, "aria-invalid", String(bad));
      input.classList.toggle("field-invalid", bad);
    }
  }

  private async start(): Promise<void> {
    const band: [number, number] = [Number(this.bandLo.value), Number(this.bandHi.value)];
    if (!band.every((f) => Number.isFinite(f) && f > 0) || !(band[0] < band[1])) {
      this.setError("band: enter 0 < from < to (Hz)", this.bandLo);
      return;
    }
    this.setError(null);
    const abort = new AbortController();
    this.abort = abort;
    setText(this.proposeButton, "proposing… (cancel)");
    this.proposeButton.setAttribute("data-busy", "");
    setText(this.status, "");
    try {
      const kind = this.searchKind.value as TriggerKind | "auto";
      this.proposal = await this.propose(this.controller.value, band, kind, abort.signal);
      this.showProposal(this.proposal);
    } catch (error) {
      if (!(error instanceof DOMException && error.name === "AbortError")) {
        this.proposal = null;
        setHidden(this.results, true);
        const band = error instanceof ApiError && error.issues.some((issue) => issue.loc.includes("band_hz"));
        this.setError(describeError(error), band ? this.bandLo : undefined);
      }
    } finally {
      this.abort = null;
      setText(this.proposeButton, "propose");
      this.proposeButton.removeAttribute("data-busy");
      this.refresh(this.store.state);
    }
  }

  private showProposal(p: DesignTriggerResponse): void {
    setText(this.resultCells.kind, p.kind);
    setText(this.resultCells.corner_hz, formatNumber(p.corner_hz, 4));
    setText(this.resultCells.df_phase_change_deg, formatNumber(p.df_phase_change_deg, 3));
    setText(this.resultCells.restores, p.restores_two_resets ? "yes" : "no");
    this.body.replaceChildren(...p.points.map((point) => el("tr", { "data-freq-hz": String(point.freq_hz) },
      el("th", { scope: "row" }, formatNumber(point.freq_hz, 3)),
      ...COLUMNS.map(([key]) => el("td", { "data-metric": key },
        formatNumber(point[key] as number | null, key.includes("peak") ? 4 : 3))))));
    setText(this.note, p.note);
    setHidden(this.results, false);
  }

  /** Show the design's trigger (after any change; cheap: writes that skip equal values). */
  refresh(design: DesignState): void {
    const trigger = design.trigger;
    setProp(this.kind, "value", trigger.kind);
    const off = trigger.kind === "none";
    setProp(this.slider, "disabled", off);
    setProp(this.corner, "disabled", off);
    setProp(this.slider, "value",
      String(logSliderPosition(trigger.cornerHz, CORNER_RANGE_HZ[0], CORNER_RANGE_HZ[1], SLIDER_STEPS)));
    if (document.activeElement !== this.corner) {
      setProp(this.corner, "value", formatNumber(freqHzToDisplay(trigger.cornerHz, design.units), 6));
    }
    setText(this.cornerUnit, unitLabel(design.units));
    if (document.activeElement !== this.interval) {
      setProp(this.interval, "value", formatNumber(trigger.minResetIntervalS * 1000, 6));
    }
    for (const [id, box] of this.applies) {
      setProp(box, "checked", !trigger.exclude.includes(id));
      setProp(box, "disabled", off); // the interval is the simulations' own: it applies to every reset controller
    }
    const tf = triggerTf(trigger.kind, trigger.cornerHz);
    let text = describeTrigger(trigger);
    if (tf) {
      const sine = design.scenario.sineFreqHz;
      const at = triggerResponse(tf, sine);
      text += `; ∠C_s at the sine's ${formatNumber(sine, 4)} Hz: ${formatNumber(at.phaseDeg, 3)}° (resets move by it)`;
    }
    setText(this.summary, text);
    setAttr(this.section, "data-trigger-kind", trigger.kind);
    const p = this.proposal;
    const applied = p !== null && trigger.kind === p.kind && Math.abs(trigger.cornerHz / p.corner_hz - 1) < 1e-5;
    setProp(this.applyButton, "disabled", p === null || applied);
    if (p) setText(this.status, applied ? "applied" : "");
  }

  /** The Bode handle of the corner: on the loop magnitude of the first visible triggered controller. */
  handle(): HandleSpec {
    return {
      param: "trigger_corner",
      label: "f_z",
      controllers: [],
      custom: {
        value: (design) => (design.trigger.kind === "none" ? null : design.trigger.cornerHz * RAD_PER_HZ),
        controllers: (design) => [...resetControllers()].filter((id) => !design.trigger.exclude.includes(id)),
        set: (wRadS, live) => {
          const hz = Math.min(Math.max(wRadS / RAD_PER_HZ, CORNER_RANGE_HZ[0]), CORNER_RANGE_HZ[1]);
          this.store.update({ trigger: { ...copyTrigger(this.store.state.trigger), cornerHz: Number(hz.toPrecision(6)) } },
            { live });
        },
      },
    };
  }
}
