// "Export controller": POST /api/export discretises one controller of the current design (Tustin at fs, the
// reset law as in the simulation) and returns a C header and source and a JSON description, offered as downloads.

import { describeError } from "../api";
import type { PresetController, ExportRequest, ExportResponse } from "../types";
import { formatNumber } from "../numeric";
import { download, el, uniqueId, setText, setHidden } from "./dom";

export interface ExportContext {
  /** The request for controller `id` of the current design. */
  request(id: string, fsHz: number, name: string): ExportRequest;
  run(request: ExportRequest, signal: AbortSignal): Promise<ExportResponse>;
  onBusy(busy: boolean): void;
}

const NAME_PATTERN = /^[A-Za-z_][A-Za-z0-9_]{0,40}$/;

export class ExportPanel {
  private readonly controller: HTMLSelectElement;
  private readonly fs: HTMLInputElement;
  private readonly name: HTMLInputElement;
  private readonly status: HTMLElement;
  private readonly error: HTMLElement;
  private readonly buttons: HTMLButtonElement[];
  private abort: AbortController | null = null;

  constructor(parent: HTMLElement, controllers: PresetController[], private readonly context: ExportContext) {
    const controllerId = uniqueId("export-controller");
    const fsId = uniqueId("export-fs");
    const nameId = uniqueId("export-name");
    this.controller = el("select", { id: controllerId, "data-export": "controller" },
      ...controllers.map((c) => el("option", { value: c.id }, c.name)));
    this.controller.value = controllers.some((c) => c.id === "cglp_pi2d") ? "cglp_pi2d" : controllers[0]?.id ?? "";
    this.fs = el("input", { type: "number", id: fsId, min: 100, max: 1_000_000, step: "any", value: 10_000,
      "data-export": "fs_hz" });
    this.name = el("input", { type: "text", id: nameId, value: "resetlab", spellcheck: "false", "data-export": "name",
      title: "C identifier prefix and file name (letters, digits, _)" });
    const cButton = el("button", { type: "button", "data-action": "export-c",
      title: "Download NAME.h and NAME.c (discrete state space with the reset law)" }, "download .h + .c");
    const jsonButton = el("button", { type: "button", "data-action": "export-json",
      title: "Download NAME.json (matrices, reset states, γ, sample rate)" }, "download .json");
    cButton.addEventListener("click", () => void this.export(["h", "c"]));
    jsonButton.addEventListener("click", () => void this.export(["json"]));
    this.buttons = [cButton, jsonButton];
    this.status = el("span", { class: "hint", role: "status", "data-export-status": "" });
    this.error = el("div", { class: "param-error", role: "alert", "data-error-for": "export", hidden: true });
    for (const input of [this.fs, this.name]) input.addEventListener("input", () => this.setError(null));
    parent.append(el("div", { class: "export-panel", "data-panel": "export" },
      el("div", { class: "export-grid" },
        el("label", { for: controllerId }, "controller"), this.controller,
        el("label", { for: fsId }, "fs (Hz)"), this.fs,
        el("label", { for: nameId }, "name"), this.name),
      el("div", { class: "row-buttons" }, cButton, jsonButton),
      this.error, this.status,
      el("p", { class: "hint" }, "Discretised at fs for the current parameters and plant (the gain scale of the " +
        "bandwidth normalisation is included).")));
  }

  private setError(message: string | null): void {
    setHidden(this.error, message === null);
    setText(this.error, message ?? "");
  }

  private async export(kinds: ("h" | "c" | "json")[]): Promise<void> {
    const fsHz = Number(this.fs.value);
    if (this.fs.value.trim() === "" || !Number.isFinite(fsHz) || fsHz < 100 || fsHz > 1_000_000) {
      this.fs.setAttribute("aria-invalid", "true");
      return this.setError("fs must be a number between 100 Hz and 1 MHz");
    }
    const name = this.name.value.trim();
    if (!NAME_PATTERN.test(name)) {
      this.name.setAttribute("aria-invalid", "true");
      return this.setError("name: a C identifier (letter or _, then letters, digits, _; at most 41 characters)");
    }
    this.fs.removeAttribute("aria-invalid");
    this.name.removeAttribute("aria-invalid");
    this.setError(null);
    this.abort?.abort();
    const abort = new AbortController();
    this.abort = abort;
    this.buttons.forEach((b) => b.setAttribute("data-busy", ""));
    setText(this.status, "exporting…");
    this.context.onBusy(true);
    try {
      const response = await this.context.run(this.context.request(this.controller.value, fsHz, name), abort.signal);
      const names: string[] = [];
      for (const kind of kinds) {
        const fileName = `${response.name}.${kind}`;
        const text = response.files[fileName] ?? (kind === "json" ? JSON.stringify(response.json, null, 2) : undefined);
        if (text === undefined) throw new Error(`the server sent no ${fileName}`);
        download(fileName, text, kind === "json" ? "application/json" : "text/x-c");
        names.push(fileName);
      }
      this.status.textContent = `${names.join(", ")}: ${this.controller.selectedOptions[0]?.text ?? ""} at ` +
        `${formatNumber(response.fs_hz, 6)} Hz, gain scale ${formatNumber(response.gain_scale, 5)}`;
    } catch (error) {
      const aborted = error instanceof DOMException && error.name === "AbortError";
      if (!aborted) {
        this.setError(describeError(error));
        setText(this.status, "");
      }
    } finally {
      if (this.abort === abort) {
        this.abort = null;
        this.buttons.forEach((b) => b.removeAttribute("data-busy"));
        this.context.onBusy(false);
      }
    }
  }
}
