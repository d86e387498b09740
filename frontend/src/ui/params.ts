// The parameter panel: for every parameter a labelled slider (log scale for frequencies and gains, linear
// for γ) and a numeric entry, plus the normalise toggle. Each row is
//   <div class="param" data-param="NAME"> <label> <input type=range data-param=NAME> <input type=number
//   data-param=NAME> <span class=unit> <div class="param-error" role=alert> </div>
// Values shown are in the display unit (Hz or rad/s); the store always holds rad/s.

import {
  displayToRadS, formatNumber, linearSliderPosition, linearSliderValue, logSliderPosition, logSliderValue,
  radSToDisplay, unitLabel,
} from "../numeric";
import { isAngularFrequency, isLogScale, paramProblem, type DesignState, type DesignSpec } from "../state";
import type { DesignStore } from "../store";
import type { ParamSpec } from "../types";
import { el, uniqueId, setText, setHidden, setAttr } from "./dom";

/** Slider resolution: 100 positions per decade on log sliders. */
const POSITIONS_PER_DECADE = 100;
const LINEAR_POSITIONS = 198;

interface ParamRow {
  name: string;
  spec: ParamSpec;
  row: HTMLElement;
  slider?: HTMLInputElement;
  number?: HTMLInputElement;
  checkbox?: HTMLInputElement;
  unit?: HTMLElement;
  error: HTMLElement;
  steps: number;
  log: boolean;
}

export class ParamPanel {
  private readonly rows = new Map<string, ParamRow>();
  private readonly localErrors = new Map<string, string>();
  private readonly serverErrors = new Map<string, string>();

  constructor(parent: HTMLElement, private readonly spec: DesignSpec, private readonly store: DesignStore) {
    for (const [name, paramSpec] of Object.entries(spec.params)) {
      const row = this.buildRow(name, paramSpec);
      this.rows.set(name, row);
      parent.append(row.row);
    }
    this.refresh(store.state);
  }

  private buildRow(name: string, paramSpec: ParamSpec): ParamRow {
    const error = el("div", { class: "param-error", role: "alert", "data-error-for": name, hidden: true });
    const labelText = paramSpec.label || name;
    if (typeof paramSpec.value === "boolean") {
      const id = uniqueId(`param-${name}`);
      const checkbox = el("input", { type: "checkbox", id, "data-param": name });
      checkbox.addEventListener("change", () => this.store.setParam(name, checkbox.checked));
      const row = el("div", { class: "param param-toggle", "data-param": name },
        checkbox, el("label", { for: id }, labelText), error);
      return { name, spec: paramSpec, row, checkbox, error, steps: 0, log: false };
    }
    const log = isLogScale(paramSpec);
    const min = paramSpec.min ?? 0;
    const max = paramSpec.max ?? 1;
    const steps = log ? Math.round(POSITIONS_PER_DECADE * Math.log10(max / min)) : LINEAR_POSITIONS;
    const numberId = uniqueId(`param-${name}`);
    const slider = el("input", {
      type: "range", min: 0, max: steps, step: 1, "data-param": name,
      "aria-label": `${labelText} (slider${log ? ", log scale" : ""})`,
    });
    const number = el("input", { type: "number", id: numberId, step: "any", "data-param": name, class: "param-number" });
    const unit = el("span", { class: "unit" });
    const label = el("label", { for: numberId, title: name }, labelText);
    const row = el("div", { class: "param", "data-param": name }, label,
      el("div", { class: "param-inputs" }, slider, number, unit), error);
    const entry: ParamRow = { name, spec: paramSpec, row, slider, number, unit, error, steps, log };

    slider.addEventListener("input", () => {
      const position = Number(slider.value);
      const value = log ? logSliderValue(position, min, max, steps) : linearSliderValue(position, min, max, steps);
      this.localErrors.delete(name);
      this.store.setParam(name, Number(value.toPrecision(6)), { live: true });
    });
    // `change` fires on release (and on each keyboard step): full-quality update. A drag that ends where it began
    // fires no `change`, so the release of the pointer ends the drag too (wherever it happens); commit() announces
    // the end of a drag once.
    slider.addEventListener("change", () => this.store.commit());
    slider.addEventListener("pointerdown", () => {
      this.store.grab(name);
      const release = () => {
        window.removeEventListener("pointerup", release, true);
        window.removeEventListener("pointercancel", release, true);
        this.store.commit();
      };
      window.addEventListener("pointerup", release, true);
      window.addEventListener("pointercancel", release, true);
    });
    number.addEventListener("change", () => this.commitNumber(entry));
    number.addEventListener("keydown", (event) => {
      if (event.key === "Enter") this.commitNumber(entry);
    });
    return entry;
  }

  private commitNumber(entry: ParamRow): void {
    const input = entry.number!;
    const text = input.value.trim();
    const displayed = Number(text);
    if (input.validity.badInput || text === "" || !Number.isFinite(displayed)) {
      this.localErrors.set(entry.name, `${entry.name}: enter a number`);
      this.showError(entry.name);
      return;
    }
    const value = isAngularFrequency(entry.spec) ? displayToRadS(displayed, this.store.state.units) : displayed;
    const problem = paramProblem(entry.name, entry.spec, value);
    if (problem) {
      this.localErrors.set(entry.name, problem);
      this.showError(entry.name);
      return;
    }
    this.localErrors.delete(entry.name);
    this.showError(entry.name);
    if (value === this.store.state.params[entry.name]) {
      this.refresh(this.store.state);
    } else {
      this.store.setParam(entry.name, value);
    }
  }

  /** Server-side validation errors, by parameter name (replaces the previous set). */
  setServerErrors(errors: Map<string, string>): void {
    const names = new Set([...this.serverErrors.keys(), ...errors.keys()]);
    this.serverErrors.clear();
    for (const [name, message] of errors) this.serverErrors.set(name, message);
    for (const name of names) this.showError(name);
  }

  hasRow(name: string): boolean {
    return this.rows.has(name);
  }

  private showError(name: string): void {
    const entry = this.rows.get(name);
    if (!entry) return;
    const message = this.localErrors.get(name) ?? this.serverErrors.get(name) ?? null;
    setHidden(entry.error, message === null);
    setText(entry.error, message ?? "");
    entry.row.toggleAttribute("data-invalid", message !== null);
    if (entry.number) setAttr(entry.number, "aria-invalid", String(message !== null));
    if (message !== null) entry.number?.setAttribute("aria-describedby", entry.error.id || this.errorId(entry));
  }

  private errorId(entry: ParamRow): string {
    entry.error.id = uniqueId(`error-${entry.name}`);
    return entry.error.id;
  }

  /** Show the design's values (after any change: drag, handle, hash, file, defaults, unit toggle). */
  refresh(design: DesignState): void {
    for (const entry of this.rows.values()) {
      const value = design.params[entry.name];
      if (entry.checkbox) {
        entry.checkbox.checked = Boolean(value);
        continue;
      }
      if (typeof value !== "number") continue;
      const min = entry.spec.min ?? 0;
      const max = entry.spec.max ?? 1;
      const position = entry.log
        ? logSliderPosition(value, min, max, entry.steps)
        : linearSliderPosition(value, min, max, entry.steps);
      if (Number(entry.slider!.value) !== position) entry.slider!.value = String(position);
      const angular = isAngularFrequency(entry.spec);
      const shown = angular ? radSToDisplay(value, design.units) : value;
      // Do not rewrite an entry the user is typing into, unless it is showing a stale value.
      const input = entry.number!;
      if (document.activeElement !== input || !this.localErrors.has(entry.name)) {
        const text = formatNumber(shown, 6);
        if (input.value !== text && !(document.activeElement === input && Number(input.value) === shown)) {
          input.value = text;
        }
      }
      if (entry.unit) setText(entry.unit, angular ? unitLabel(design.units) : entry.spec.unit);
      setAttr(entry.slider!, "aria-valuetext", `${formatNumber(shown, 4)} ${entry.unit?.textContent ?? ""}`.trim());
    }
  }

  /** Forget errors about values that are no longer in the design (e.g. after loading defaults). */
  clearLocalErrors(): void {
    const names = [...this.localErrors.keys()];
    this.localErrors.clear();
    for (const name of names) this.showError(name);
  }

  get specs(): DesignSpec {
    return this.spec;
  }
}
