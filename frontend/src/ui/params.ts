// The parameter panel: for every parameter a labelled slider (log scale for frequencies and gains, linear
// for γ) and a numeric entry, plus the normalise toggle. Each row is
//   <div class="param" data-param="NAME"> <label> <input type=range data-param=NAME> <input type=number
//   data-param=NAME> <span class=unit> <div class="param-error" role=alert> </div>
// Values shown are in the display unit (Hz or rad/s); the store always holds rad/s.

import { paramLabel, paramValueProblem, paramWords } from "../messages";
import { displayToRadS, formatNumber, radSToDisplay, unitLabel } from "../numeric";
import {
  dragValue, inWindow, keyPositions, nudge, positionOf, sliderRounded, sliderWindow, valueAt, wheelPositions,
  type SliderWindow,
} from "../slider";
import { isAngularFrequency, type DesignState, type DesignSpec } from "../state";
import type { DesignStore } from "../store";
import type { ParamSpec } from "../types";
import { el, uniqueId, setText, setHidden, setAttr } from "./dom";
import "./controls.css";

interface ParamRow {
  name: string;
  spec: ParamSpec;
  row: HTMLElement;
  slider?: HTMLInputElement;
  number?: HTMLInputElement;
  checkbox?: HTMLInputElement;
  unit?: HTMLElement;
  error: HTMLElement;
  /** The values the slider spans now (re-centred on the value when a drag ends or the value leaves it). */
  window: SliderWindow;
  /** The span and units its title was written for. */
  spanKey?: string;
}

/** A drag of a slider: where the pointer was when it (or the current Shift state) began, and whether Shift is held. */
interface SliderDrag {
  name: string;
  anchor: { position: number; value: number };
  fine: boolean;
}

/** A wheel burst on a slider commits this long after its last notch. */
const WHEEL_COMMIT_MS = 350;

export class ParamPanel {
  private readonly rows = new Map<string, ParamRow>();
  private readonly localErrors = new Map<string, string>();
  private readonly serverErrors = new Map<string, string>();
  /** Values the panel refused (API units), to word their messages again in another display unit. */
  private readonly refused = new Map<string, number>();
  private units: DesignState["units"] | null = null;
  private drag: SliderDrag | null = null;
  private wheelTimer: ReturnType<typeof setTimeout> | null = null;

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
      return { name, spec: paramSpec, row, checkbox, error, window: { log: false, low: 0, high: 1, steps: 1 } };
    }
    const initial = this.store.state.params[name];
    const span = sliderWindow(paramSpec, typeof initial === "number" ? initial : (paramSpec.value as number));
    const numberId = uniqueId(`param-${name}`);
    const slider = el("input", {
      type: "range", min: 0, max: span.steps, step: 1, "data-param": name,
      "aria-label": `${labelText} (slider${span.log ? ", log scale" : ""}; Shift, wheel: fine)`,
    });
    const number = el("input", { type: "number", id: numberId, step: "any", "data-param": name, class: "param-number" });
    const unit = el("span", { class: "unit" });
    const label = el("label", { for: numberId, title: name }, labelText);
    const row = el("div", { class: "param", "data-param": name }, label,
      el("div", { class: "param-inputs" }, slider, number, unit), error);
    const entry: ParamRow = { name, spec: paramSpec, row, slider, number, unit, error, window: span };
    this.bindSlider(entry, slider);
    number.addEventListener("change", () => this.commitNumber(entry));
    number.addEventListener("keydown", (event) => {
      if (event.key === "Enter") this.commitNumber(entry);
    });
    return entry;
  }

  private bindSlider(entry: ParamRow, slider: HTMLInputElement): void {
    const { name } = entry;
    const current = () => this.store.state.params[name] as number;
    slider.addEventListener("input", () => {
      const position = Number(slider.value);
      const drag = this.drag?.name === name ? this.drag : null;
      const value = drag ? dragValue(entry.spec, entry.window, drag.anchor, position, drag.fine)
        : sliderRounded(valueAt(entry.window, position));
      this.localErrors.delete(name);
      this.store.setParam(name, value, { live: true });
    });
    // `change` fires on release: full-quality update. A drag that ends where it began fires no `change`, so the
    // release of the pointer ends the drag too (wherever it happens); commit() announces the end of a drag once.
    slider.addEventListener("change", () => this.store.commit());
    slider.addEventListener("pointerdown", (event) => {
      this.store.grab(name);
      this.drag = { name, anchor: { position: Number(slider.value), value: current() }, fine: event.shiftKey };
      // Shift pressed or released during the drag: the motion from here on is fine (or coarse) from the value now
      const shift = (fine: boolean) => {
        const drag = this.drag;
        if (!drag || drag.name !== name || drag.fine === fine) return;
        this.drag = { name, anchor: { position: Number(slider.value), value: current() }, fine };
      };
      const onMove = (move: PointerEvent) => shift(move.shiftKey);
      const onKey = (key: KeyboardEvent) => {
        if (key.key === "Shift") shift(key.type === "keydown");
      };
      const release = () => {
        window.removeEventListener("pointerup", release, true);
        window.removeEventListener("pointercancel", release, true);
        window.removeEventListener("pointermove", onMove, true);
        window.removeEventListener("keydown", onKey, true);
        window.removeEventListener("keyup", onKey, true);
        this.drag = null;
        this.recentre(entry);
        this.store.commit();
        this.refresh(this.store.state);
      };
      window.addEventListener("pointermove", onMove, true);
      window.addEventListener("keydown", onKey, true);
      window.addEventListener("keyup", onKey, true);
      window.addEventListener("pointerup", release, true);
      window.addEventListener("pointercancel", release, true);
    });
    // Keys: ←/→ (↓/↑) one step, PageDown/PageUp ten, Shift a tenth of that; each step a committed change.
    slider.addEventListener("keydown", (event) => {
      const positions = keyPositions(event.key, event.shiftKey);
      if (positions === null) return;
      event.preventDefault();
      this.step(entry, positions, false);
    });
    // Wheel: a notch two steps, Shift a fifth of a step; a burst is one live change committed when it stops.
    slider.addEventListener("wheel", (event) => {
      const positions = wheelPositions(event.deltaY, event.deltaX, event.shiftKey);
      if (positions === 0) return;
      event.preventDefault();
      if (this.wheelTimer === null) this.store.grab(name);
      else clearTimeout(this.wheelTimer);
      this.step(entry, positions, true);
      this.wheelTimer = setTimeout(() => {
        this.wheelTimer = null;
        this.recentre(entry);
        this.store.commit();
        this.refresh(this.store.state);
      }, WHEEL_COMMIT_MS);
    }, { passive: false });
  }

  /** Move parameter `entry` by `positions` slider positions from its value (live: part of a wheel burst). */
  private step(entry: ParamRow, positions: number, live: boolean): void {
    const value = this.store.state.params[entry.name];
    if (typeof value !== "number") return;
    const next = nudge(entry.spec, entry.window, value, positions);
    this.localErrors.delete(entry.name);
    this.showError(entry.name);
    if (!inWindow(entry.window, next)) entry.window = sliderWindow(entry.spec, next);
    if (next !== value) this.store.setParam(entry.name, next, { live });
  }

  /** The slider spans two decades centred on the parameter's value again. */
  private recentre(entry: ParamRow): void {
    const value = this.store.state.params[entry.name];
    if (typeof value === "number") entry.window = sliderWindow(entry.spec, value);
  }

  private commitNumber(entry: ParamRow): void {
    const input = entry.number!;
    const text = input.value.trim();
    const displayed = Number(text);
    if (input.validity.badInput || text === "" || !Number.isFinite(displayed)) {
      this.localErrors.set(entry.name, `${paramLabel(entry.name, entry.spec)}: enter a number`);
      this.showError(entry.name);
      return;
    }
    const units = this.store.state.units;
    const value = isAngularFrequency(entry.spec) ? displayToRadS(displayed, units) : displayed;
    const problem = paramValueProblem(entry.name, entry.spec, value, units);
    if (problem) {
      this.localErrors.set(entry.name, problem);
      this.refused.set(entry.name, value);
      this.showError(entry.name);
      return;
    }
    this.localErrors.delete(entry.name);
    this.refused.delete(entry.name);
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
    entry.number?.classList.toggle("field-invalid", message !== null);
    if (message !== null) entry.number?.setAttribute("aria-describedby", entry.error.id || this.errorId(entry));
  }

  private errorId(entry: ParamRow): string {
    entry.error.id = uniqueId(`error-${entry.name}`);
    return entry.error.id;
  }

  /** Show the design's values (after any change: drag, handle, hash, file, defaults, unit toggle). */
  refresh(design: DesignState): void {
    if (design.units !== this.units) {
      this.units = design.units;
      for (const [name, value] of this.refused) {
        const entry = this.rows.get(name);
        const problem = entry && this.localErrors.has(name) ? paramValueProblem(name, entry.spec, value, design.units) : null;
        if (problem) this.localErrors.set(name, problem);
        else this.refused.delete(name);
        this.showError(name);
      }
    }
    for (const entry of this.rows.values()) {
      const value = design.params[entry.name];
      if (entry.checkbox) {
        entry.checkbox.checked = Boolean(value);
        continue;
      }
      if (typeof value !== "number") continue;
      const slider = entry.slider!;
      const dragged = this.drag?.name === entry.name;
      // a value from elsewhere (typed, a handle, a link, the helper) outside the span: the span moves to it
      if (!dragged && !inWindow(entry.window, value)) entry.window = sliderWindow(entry.spec, value);
      if (slider.max !== String(entry.window.steps)) slider.max = String(entry.window.steps);
      const spanKey = `${entry.window.low}|${entry.window.high}|${design.units}`;
      if (entry.spanKey !== spanKey) { // what the slider spans, in its title (not rebuilt per drag step)
        entry.spanKey = spanKey;
        const words = paramWords(entry.name, entry.spec, design.units);
        slider.title = `${words.format(entry.window.low)} … ${words.format(entry.window.high)}` +
          " (re-centred on release; Shift: fine; wheel: steps)";
      }
      // during a drag the thumb stays under the pointer (with Shift, the value moves slower than the thumb)
      const position = Math.round(positionOf(entry.window, value));
      if (!dragged && Number(slider.value) !== position) slider.value = String(position);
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
    this.refused.clear();
    for (const name of names) this.showError(name);
  }

  get specs(): DesignSpec {
    return this.spec;
  }
}
