// Left-panel sections besides the parameters: controller visibility and plant (the scenario: scenario.ts).

import { controllerStyle } from "../controllers";
import { parseFrfCsv, type FrfLayout } from "../frf";
import { formatNumber } from "../numeric";
import { FRF_NO_TIME_MODEL, type DesignState, type PlantState } from "../state";
import type { DesignStore } from "../store";
import type { PresetController } from "../types";
import { el, uniqueId, setProp, setText, setHidden } from "./dom";

export class ControllerToggles {
  private readonly boxes = new Map<string, HTMLInputElement>();

  constructor(parent: HTMLElement, controllers: PresetController[], store: DesignStore) {
    const list = el("ul", { class: "toggle-list" });
    controllers.forEach((controller, index) => {
      const style = controllerStyle(controller.id, index, controller.name);
      const id = uniqueId(`toggle-${controller.id}`);
      const box = el("input", { type: "checkbox", id, "data-toggle": controller.id });
      box.addEventListener("change", () => store.setVisible(controller.id, box.checked));
      const swatch = el("span", { class: "swatch", "aria-hidden": "true" });
      swatch.style.background = style.colour;
      if (style.dash) swatch.classList.add("dashed");
      list.append(el("li", {}, box, el("label", { for: id }, swatch, style.name)));
      this.boxes.set(controller.id, box);
    });
    const all = el("button", { type: "button", class: "small" }, "all");
    const none = el("button", { type: "button", class: "small" }, "none");
    const setAll = (shown: boolean) =>
      store.update({ visible: Object.fromEntries(controllers.map((c) => [c.id, shown])) });
    all.addEventListener("click", () => setAll(true));
    none.addEventListener("click", () => setAll(false));
    parent.append(list, el("div", { class: "row-buttons" }, el("span", {}, "show "), all, none));
    this.refresh(store.state);
  }

  refresh(design: DesignState): void {
    for (const [id, box] of this.boxes) setProp(box, "checked", design.visible[id] ?? false);
  }
}

function parseCoefficients(text: string): number[] | null {
  const items = text.split(/[\s,;]+/).filter((item) => item !== "");
  const values = items.map(Number);
  return values.length > 0 && values.every(Number.isFinite) ? values : null;
}

/** An inline error next to a panel: the panel's own check wins over the server's 422 until it clears. */
class InlineError {
  readonly element: HTMLElement;
  private local: string | null = null;
  private server: string | null = null;

  constructor(errorFor: string) {
    this.element = el("div", { class: "param-error", role: "alert", "data-error-for": errorFor, hidden: true });
  }

  setLocal(message: string | null): void {
    this.local = message;
    this.show();
  }

  setServer(message: string | null): void {
    this.server = message;
    this.show();
  }

  private show(): void {
    const message = this.local ?? this.server;
    setHidden(this.element, message === null);
    setText(this.element, message ?? "");
  }
}

/** The stage model's transfer function in GET /api/presets' plants: where a custom one starts from. */
export function stageHint(plants: unknown[]): { num?: number[]; den?: number[]; delay_s?: number } | null {
  for (const plant of plants) {
    const candidate = plant as { num?: unknown; den?: unknown; delay_s?: unknown };
    if (Array.isArray(candidate.num) && Array.isArray(candidate.den)) {
      return { num: candidate.num as number[], den: candidate.den as number[],
        delay_s: typeof candidate.delay_s === "number" ? candidate.delay_s : 0 };
    }
  }
  return null;
}

/** Plant: the stage model, a custom transfer function with delay, or a measured FRF (analysis only). */
export class PlantPanel {
  private readonly radios = new Map<PlantState["kind"], HTMLInputElement>();
  private readonly numInput: HTMLInputElement;
  private readonly denInput: HTMLInputElement;
  private readonly delayInput: HTMLInputElement;
  private readonly fileStatus: HTMLElement;
  private readonly layoutSelect: HTMLSelectElement;
  private readonly error: InlineError;
  private readonly tfSection: HTMLElement;
  private readonly frdSection: HTMLElement;
  private loadedFrf: Extract<PlantState, { kind: "frd" }> | null = null;

  constructor(parent: HTMLElement, private readonly store: DesignStore, plants: unknown[]) {
    const hint = stageHint(plants);
    const group = uniqueId("plant-kind");
    const choices: [PlantState["kind"], string][] = [
      ["stage", "stage model (paper)"],
      ["tf", "custom transfer function"],
      ["frd", "measured FRF (CSV)"],
    ];
    const radioList = el("div", { class: "radio-list", role: "radiogroup", "aria-label": "Plant" });
    for (const [kind, text] of choices) {
      const id = uniqueId(`plant-${kind}`);
      const radio = el("input", { type: "radio", name: group, id, value: kind, "data-plant-kind": kind });
      radio.addEventListener("change", () => this.choose(kind));
      radioList.append(el("div", {}, radio, el("label", { for: id }, text)));
      this.radios.set(kind, radio);
    }

    const numId = uniqueId("plant-num");
    const denId = uniqueId("plant-den");
    const delayId = uniqueId("plant-delay");
    this.numInput = el("input", { type: "text", id: numId, "data-plant": "num", spellcheck: "false",
      value: hint?.num?.join(", ") ?? "", placeholder: "e.g. 1" });
    this.denInput = el("input", { type: "text", id: denId, "data-plant": "den", spellcheck: "false",
      value: hint?.den?.join(", ") ?? "", placeholder: "e.g. 1, 2, 1" });
    this.delayInput = el("input", { type: "number", id: delayId, step: "any", min: 0, "data-plant": "delay_s",
      value: String(hint?.delay_s ?? 0) });
    const applyTf = el("button", { type: "button", "data-plant-apply": "tf" }, "apply TF");
    applyTf.addEventListener("click", () => this.applyTf());
    for (const input of [this.numInput, this.denInput, this.delayInput]) {
      input.addEventListener("keydown", (event) => {
        if (event.key === "Enter") this.applyTf();
      });
    }
    this.tfSection = el("div", { class: "plant-tf" },
      el("label", { for: numId }, "num (descending powers of s)"), this.numInput,
      el("label", { for: denId }, "den"), this.denInput,
      el("label", { for: delayId }, "delay_s (s)"), this.delayInput, applyTf);

    const fileId = uniqueId("plant-file");
    const layoutId = uniqueId("plant-layout");
    const fileInput = el("input", { type: "file", id: fileId, accept: ".csv,.txt,text/csv", "data-plant": "frf-file" });
    this.layoutSelect = el("select", { id: layoutId, "data-plant": "frf-layout" },
      el("option", { value: "mag_phase" }, "freq_hz, mag_db, phase_deg"),
      el("option", { value: "re_im" }, "freq_hz, re, im"));
    this.fileStatus = el("div", { class: "hint", role: "status" }, "no file loaded");
    fileInput.addEventListener("change", async () => {
      const file = fileInput.files?.[0];
      if (file) this.loadFrf(file.name, await file.text());
    });
    this.frdSection = el("div", { class: "plant-frd" },
      el("label", { for: fileId }, "FRF file"), fileInput,
      el("label", { for: layoutId }, "columns (when the file has no header)"), this.layoutSelect,
      this.fileStatus,
      el("div", { class: "hint" }, `Step and vibration plots are off: ${FRF_NO_TIME_MODEL}.`));

    this.error = new InlineError("plant");
    parent.append(radioList, this.tfSection, this.frdSection, this.error.element);
    this.refresh(store.state);
  }

  /** Load FRF text (from the file input, or a test). */
  loadFrf(name: string, text: string): void {
    try {
      const parsed = parseFrfCsv(text, this.layoutSelect.value as FrfLayout);
      this.loadedFrf = { kind: "frd", name, freqHz: parsed.freqHz, re: parsed.re, im: parsed.im };
      this.fileStatus.textContent = `${name}: ${parsed.freqHz.length} points, ${formatNumber(parsed.freqHz[0], 3)}–` +
        `${formatNumber(parsed.freqHz[parsed.freqHz.length - 1], 3)} Hz (${parsed.layout === "re_im" ? "re/im" : "dB/deg"})`;
      this.setLocalError(null);
      this.store.update({ plant: this.loadedFrf });
    } catch (error) {
      this.setLocalError(`FRF: ${(error as Error).message}`);
    }
  }

  private choose(kind: PlantState["kind"]): void {
    this.setLocalError(null);
    if (kind === "stage") this.store.update({ plant: { kind: "stage" } });
    else if (kind === "tf") this.applyTf();
    else if (this.loadedFrf) this.store.update({ plant: this.loadedFrf });
    this.showSections(kind);
  }

  private applyTf(): void {
    const num = parseCoefficients(this.numInput.value);
    const den = parseCoefficients(this.denInput.value);
    const delayS = this.delayInput.value.trim() === "" ? 0 : Number(this.delayInput.value);
    if (!num) return this.setLocalError("num: enter numbers separated by commas");
    if (!den) return this.setLocalError("den: enter numbers separated by commas");
    if (!Number.isFinite(delayS) || delayS < 0) return this.setLocalError("delay_s must be a number ≥ 0");
    this.setLocalError(null);
    this.radios.get("tf")!.checked = true;
    this.showSections("tf");
    this.store.update({ plant: { kind: "tf", num, den, delayS } });
  }

  private setLocalError(message: string | null): void {
    this.error.setLocal(message);
  }

  setServerError(message: string | null): void {
    this.error.setServer(message);
  }

  private showSections(kind: PlantState["kind"]): void {
    setHidden(this.tfSection, kind !== "tf");
    setHidden(this.frdSection, kind !== "frd");
  }

  refresh(design: DesignState): void {
    const plant = design.plant;
    setProp(this.radios.get(plant.kind)!, "checked", true);
    this.showSections(plant.kind);
    if (plant.kind === "tf") {
      setProp(this.numInput, "value", plant.num.join(", "));
      setProp(this.denInput, "value", plant.den.join(", "));
      setProp(this.delayInput, "value", String(plant.delayS));
    } else if (plant.kind === "frd" && plant !== this.loadedFrf) {
      this.loadedFrf = plant;
      setText(this.fileStatus, `${plant.name}: ${plant.freqHz.length} points`);
    }
  }
}
