// The vibration scenario panel: where the vibration enters, the sine and noise scenarios and durations (each entry
// with its unit), the measurement chain of every time plot (encoder quantisation and measurement noise, each a
// switch with its value), and the sine plot's y-range. A refused value is marked on its field (aria-invalid and
// .field-invalid) with the message under it, in the UI's words; the panel's own checks word it as the API's
// refusals are.

import { boundsProblem, positiveProblem } from "../messages";
import { SCENARIO_FIELDS, scenarioWords, type ScenarioField } from "../scenariofields";
import { PAPER_ENCODER_UM, type DesignState, type ScenarioState } from "../state";
import type { DesignStore } from "../store";
import { el, setAttr, setHidden, setProp, setText, uniqueId } from "./dom";
import "./controls.css";

/** The fields in the grid, in order (the measurement fields sit on their switches' rows). */
const GRID_FIELDS: readonly ScenarioField[] = ["sineFreqHz", "sineAmplitude", "sineDurationS", "noiseRms", "bandLowHz",
  "bandHighHz", "noiseDurationS", "stepDurationS"];

/** The simulate API's bound on a sine frequency (ScenarioSpec.freq_hz ≤ 500 kHz). */
const SINE_MAX_HZ = 5e5;
/** The simulate API's bound on a duration (ScenarioSpec.duration_s ≤ 3600 s). */
const DURATION_MAX_S = 3600;

interface FieldControl {
  input: HTMLInputElement;
  label: HTMLElement;
  error: HTMLElement;
}

export class ScenarioPanel {
  private readonly target: HTMLSelectElement;
  private readonly quantization: HTMLInputElement;
  private readonly measurementNoise: HTMLInputElement;
  private readonly sineYRange: HTMLSelectElement;
  private readonly fields = new Map<ScenarioField, FieldControl>();
  private readonly general: HTMLElement;
  private local = new Map<ScenarioField, string>();
  private server = new Map<ScenarioField, string>();
  private serverGeneral: string | null = null;

  constructor(parent: HTMLElement, private readonly store: DesignStore) {
    const targetId = uniqueId("scenario-target");
    this.target = el("select", { id: targetId, "data-scenario": "target" },
      el("option", { value: "reference" }, "reference (position locking), µm"),
      el("option", { value: "disturbance" }, "disturbance at plant input, V"));
    this.target.addEventListener("change", () => this.apply());
    const grid = el("div", { class: "scenario-grid" }, el("label", { for: targetId }, "vibration enters as"), this.target);
    for (const key of GRID_FIELDS) {
      const control = this.field(key);
      grid.append(control.label, control.input, control.error);
    }

    const quantId = uniqueId("scenario-quantization");
    this.quantization = el("input", { type: "checkbox", id: quantId, "data-scenario": "quantization" });
    const quant = this.field("quantizationUm");
    const noiseId = uniqueId("scenario-measurement-noise");
    this.measurementNoise = el("input", { type: "checkbox", id: noiseId, "data-scenario": "measurementNoise" });
    const noise = this.field("measurementNoiseUm");
    for (const box of [this.quantization, this.measurementNoise]) box.addEventListener("change", () => this.apply());
    grid.append(
      el("div", { class: "realism-row" }, this.quantization, el("label", { for: quantId }, "encoder quantisation"),
        quant.input, el("span", { class: "unit-suffix" }, "nm"),
        el("span", { class: "hint" }, `(paper: ${PAPER_ENCODER_UM * 1000} nm)`)), quant.error,
      el("div", { class: "realism-row" }, this.measurementNoise, el("label", { for: noiseId }, "measurement noise"),
        noise.input, el("span", { class: "unit-suffix" }, "nm RMS")), noise.error);
    quant.input.setAttribute("aria-label", "encoder resolution (nm)");
    noise.input.setAttribute("aria-label", "measurement noise RMS (nm)");

    const rangeId = uniqueId("scenario-sine-y");
    this.sineYRange = el("select", { id: rangeId, "data-scenario": "sineYRange" },
      el("option", { value: "steady" }, "steady state (last periods)"),
      el("option", { value: "full" }, "whole run (start-up included)"));
    this.sineYRange.addEventListener("change", () => this.apply());
    grid.append(el("label", { for: rangeId }, "sine plot y-range"), this.sineYRange);

    this.general = el("div", { class: "param-error", role: "alert", "data-error-for": "scenario", hidden: true });
    parent.append(grid, this.general);
    this.refresh(store.state);
  }

  private field(key: ScenarioField): FieldControl {
    const id = uniqueId(`scenario-${key}`);
    const input = el("input", { type: "number", id, step: "any", min: 0, "data-scenario": key });
    input.addEventListener("change", () => this.apply());
    const error = el("div", { class: "param-error field-error", role: "alert", "data-error-for": key, hidden: true });
    error.id = uniqueId(`scenario-error-${key}`);
    const control = { input, label: el("label", { for: id }), error };
    this.fields.set(key, control);
    return control;
  }

  /** The entries' values in the design's units (nm entries to µm); NaN where an entry is not a number. */
  private read(): Record<ScenarioField, number> {
    const out = {} as Record<ScenarioField, number>;
    for (const spec of SCENARIO_FIELDS) {
      const input = this.fields.get(spec.key)!.input;
      const text = input.value.trim();
      out[spec.key] = text === "" || input.validity.badInput ? Number.NaN : Number(text) / spec.scale;
    }
    return out;
  }

  private apply(): void {
    const values = this.read();
    const target = this.target.value === "disturbance" ? "disturbance" : "reference";
    const words = (key: ScenarioField) => scenarioWords(key, { target });
    const problems = new Map<ScenarioField, string>();
    const check = (key: ScenarioField, problem: string | null) => {
      if (problem) problems.set(key, problem);
    };
    check("sineFreqHz", positiveProblem(words("sineFreqHz"), values.sineFreqHz) ??
      boundsProblem(words("sineFreqHz"), values.sineFreqHz, undefined, SINE_MAX_HZ));
    for (const key of ["sineAmplitude", "noiseRms", "bandLowHz", "bandHighHz"] as const) {
      check(key, positiveProblem(words(key), values[key]));
    }
    for (const key of ["sineDurationS", "noiseDurationS", "stepDurationS"] as const) {
      check(key, positiveProblem(words(key), values[key]) ??
        boundsProblem(words(key), values[key], undefined, DURATION_MAX_S));
    }
    if (!problems.has("bandLowHz") && !problems.has("bandHighHz") && !(values.bandHighHz > values.bandLowHz)) {
      problems.set("bandHighHz", `noise band high must be > noise band low (${words("bandLowHz").format(values.bandLowHz)})`);
    }
    // a switched-off entry is not used, but a value typed in it still has to be one
    check("quantizationUm", positiveProblem(words("quantizationUm"), values.quantizationUm));
    check("measurementNoiseUm", positiveProblem(words("measurementNoiseUm"), values.measurementNoiseUm));
    this.local = problems;
    this.show();
    if (problems.size > 0) return;
    const scenario: ScenarioState = {
      target,
      sineFreqHz: values.sineFreqHz,
      sineAmplitude: values.sineAmplitude,
      sineDurationS: values.sineDurationS,
      noiseRms: values.noiseRms,
      noiseBandHz: [values.bandLowHz, values.bandHighHz],
      noiseDurationS: values.noiseDurationS,
      stepDurationS: values.stepDurationS,
      quantization: this.quantization.checked,
      quantizationUm: values.quantizationUm,
      measurementNoise: this.measurementNoise.checked,
      measurementNoiseUm: values.measurementNoiseUm,
      sineYRange: this.sineYRange.value === "full" ? "full" : "steady",
    };
    this.store.update({ scenario });
  }

  /** Forget the panel's refusals (the design was replaced: a link, Back/Forward, a file, the defaults). */
  clearLocalErrors(): void {
    if (this.local.size === 0) return;
    this.local = new Map();
    this.show();
    this.refresh(this.store.state);
  }

  /** The API's refusals of scenario fields (by field) and of the scenario as a whole. */
  setServerErrors(fields: Map<ScenarioField, string>, general: string | null): void {
    this.server = new Map(fields);
    this.serverGeneral = general;
    this.show();
  }

  /** Each field's message (the panel's own check wins over the API's), and its mark. */
  private show(): void {
    for (const [key, { input, error }] of this.fields) {
      const message = this.local.get(key) ?? this.server.get(key) ?? null;
      setHidden(error, message === null);
      setText(error, message ?? "");
      setAttr(input, "aria-invalid", String(message !== null));
      input.classList.toggle("field-invalid", message !== null);
      if (message !== null) setAttr(input, "aria-describedby", error.id);
      else input.removeAttribute("aria-describedby");
    }
    setHidden(this.general, this.serverGeneral === null);
    setText(this.general, this.serverGeneral ?? "");
  }

  refresh(design: DesignState): void {
    const scenario = design.scenario;
    setProp(this.target, "value", scenario.target);
    setProp(this.quantization, "checked", scenario.quantization);
    setProp(this.measurementNoise, "checked", scenario.measurementNoise);
    setProp(this.sineYRange, "value", scenario.sineYRange);
    const values: Record<ScenarioField, number> = {
      sineFreqHz: scenario.sineFreqHz, sineAmplitude: scenario.sineAmplitude, sineDurationS: scenario.sineDurationS,
      noiseRms: scenario.noiseRms, bandLowHz: scenario.noiseBandHz[0], bandHighHz: scenario.noiseBandHz[1],
      noiseDurationS: scenario.noiseDurationS, stepDurationS: scenario.stepDurationS,
      quantizationUm: scenario.quantizationUm, measurementNoiseUm: scenario.measurementNoiseUm,
    };
    for (const spec of SCENARIO_FIELDS) {
      const { input, label } = this.fields.get(spec.key)!;
      // an entry the panel refused keeps what was typed, so that it can be corrected
      if (document.activeElement !== input && !this.local.has(spec.key)) {
        setProp(input, "value", String(Number((values[spec.key] * spec.scale).toPrecision(12))));
      }
      setText(label, `${spec.label} (${spec.unit(scenario)})`);
    }
    setProp(this.fields.get("quantizationUm")!.input, "disabled", !scenario.quantization);
    setProp(this.fields.get("measurementNoiseUm")!.input, "disabled", !scenario.measurementNoise);
  }
}
