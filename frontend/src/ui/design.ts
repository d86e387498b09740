// CgLp design helper: ask the server (POST /api/design/cglp) for the ω_r or γ that gives a target phase lead
// of the CgLp element at ω_c, show the achieved lead and the resulting phase margin, and apply the value to
// the design (store → URL hash → replot).

import { ApiError, describeError, issueTarget } from "../api";
import { boundsProblem, formatPlain, issueWords, type FieldWords } from "../messages";
import { sameParamsExcept, solvedValue } from "../closedloop";
import { formatNumber, radSToDisplay, unitLabel } from "../numeric";
import type { DesignSpec, DesignState, ParamValue } from "../state";
import type { DesignStore } from "../store";
import type { DesignCglpResponse, DesignSolveFor } from "../types";
import { el, uniqueId, setProp, setText, setHidden } from "./dom";
import { paramIssueText } from "./issues";
import "./controls.css";

export interface DesignSolve {
  response: DesignCglpResponse;
  /** The parameters the request was made with (to tell when the answer no longer fits the design). */
  params: Record<string, ParamValue>;
  /** The plant the request was made with, as JSON. */
  plantKey: string;
}

export type DesignSolver = (
  targetLeadDeg: number, solveFor: DesignSolveFor, signal: AbortSignal,
) => Promise<DesignSolve>;

/** The target lead as the helper names and writes it; the API's bounds on it (DesignCglpRequest: ±90°). */
const LEAD_WORDS: FieldWords = { label: "target lead at ω_c", format: (value) => formatPlain(value, "°") };
const LEAD_BOUND_DEG = 90;

const SOLVE_CHOICES: [DesignSolveFor, string][] = [["w_r_rad_s", "solve for ω_r"], ["gamma", "solve for γ"]];

export class DesignHelper {
  private readonly leadInput: HTMLInputElement;
  private readonly solveFor: HTMLSelectElement;
  private readonly solveButton: HTMLButtonElement;
  private readonly applyButton: HTMLButtonElement;
  private readonly error: HTMLElement;
  private readonly status: HTMLElement;
  private readonly results: HTMLElement;
  private readonly valueLabel: HTMLElement;
  private readonly cells: Record<"value" | "lead_deg" | "phase_margin_deg", HTMLElement>;
  private solved: DesignSolve | null = null;
  private abort: AbortController | null = null;

  constructor(
    parent: HTMLElement,
    private readonly store: DesignStore,
    private readonly spec: DesignSpec,
    private readonly solve: DesignSolver,
    private readonly plantKey: () => string,
  ) {
    const leadId = uniqueId("design-lead");
    this.leadInput = el("input", { type: "number", id: leadId, step: "any", placeholder: "e.g. 11",
      "data-design": "target_lead_deg", "aria-describedby": null });
    this.solveFor = el("select", { "data-design": "solve_for", "aria-label": "parameter to solve for" },
      ...SOLVE_CHOICES.map(([value, text]) => el("option", { value }, text)));
    this.solveButton = el("button", { type: "button", "data-action": "design-solve" }, "solve");
    this.applyButton = el("button", { type: "button", "data-action": "design-apply", disabled: true,
      title: "Set the solved value in the design" }, "apply");
    this.error = el("div", { class: "param-error", role: "alert", "data-error-for": "design", hidden: true });
    this.error.id = uniqueId("design-error");
    this.status = el("span", { class: "hint", role: "status", "data-design-status": "" });
    this.valueLabel = el("th", { scope: "row" }, "ω_r");
    this.cells = {
      value: el("td", { "data-design-result": "value" }, "—"),
      lead_deg: el("td", { "data-design-result": "lead_deg" }, "—"),
      phase_margin_deg: el("td", { "data-design-result": "phase_margin_deg" }, "—"),
    };
    this.results = el("table", { class: "data-table design-results", "data-design-results": "", hidden: true },
      el("tbody", {},
        el("tr", {}, this.valueLabel, this.cells.value),
        el("tr", {}, el("th", { scope: "row", title: "phase lead of the CgLp element's DF at ω_c" }, "lead at ω_c (°)"),
          this.cells.lead_deg),
        el("tr", {}, el("th", { scope: "row", title: "DF phase margin of CgLp-PI²D with the solved value" }, "PM (°)"),
          this.cells.phase_margin_deg)));

    this.solveButton.addEventListener("click", () => (this.abort ? this.abort.abort() : void this.start()));
    this.leadInput.addEventListener("keydown", (event) => {
      if (event.key === "Enter" && !this.abort) void this.start();
    });
    this.leadInput.addEventListener("input", () => this.setError(null));
    this.applyButton.addEventListener("click", () => this.apply());

    parent.append(el("div", { class: "design-helper" },
      el("label", { for: leadId }, "target lead at ω_c (°)"),
      el("div", { class: "design-inputs" }, this.leadInput, this.solveFor, this.solveButton),
      this.error, this.results,
      el("div", { class: "row-buttons" }, this.applyButton, this.status)));
  }

  private setError(message: string | null): void {
    setHidden(this.error, message === null);
    setText(this.error, message ?? "");
    this.leadInput.setAttribute("aria-invalid", String(message !== null));
    this.leadInput.classList.toggle("field-invalid", message !== null);
    if (message !== null) this.leadInput.setAttribute("aria-describedby", this.error.id);
    else this.leadInput.removeAttribute("aria-describedby");
  }

  private async start(): Promise<void> {
    const text = this.leadInput.value.trim();
    const target = Number(text);
    if (text === "" || this.leadInput.validity.badInput || !Number.isFinite(target)) {
      this.setError(`${LEAD_WORDS.label}: enter the phase lead in degrees`);
      return;
    }
    const outside = boundsProblem(LEAD_WORDS, target, -LEAD_BOUND_DEG, LEAD_BOUND_DEG);
    if (outside) {
      this.setError(outside);
      return;
    }
    this.setError(null);
    const abort = new AbortController();
    this.abort = abort;
    setText(this.solveButton, "solving… (cancel)");
    this.solveButton.setAttribute("data-busy", "");
    setText(this.status, "");
    try {
      this.solved = await this.solve(target, this.solveFor.value as DesignSolveFor, abort.signal);
      this.refresh(this.store.state);
    } catch (error) {
      const aborted = error instanceof DOMException && error.name === "AbortError";
      if (!aborted) {
        this.solved = null;
        this.setError(this.errorText(error));
        this.refresh(this.store.state);
      }
    } finally {
      this.abort = null;
      setText(this.solveButton, "solve");
      this.solveButton.removeAttribute("data-busy");
    }
  }

  /** A refusal in the helper's words: the target lead or a parameter by its label and unit, else the API's text. */
  private errorText(error: unknown): string {
    if (!(error instanceof ApiError) || error.issues.length === 0) return describeError(error);
    const design = this.store.state;
    return [...new Set(error.issues.map((issue) => {
      if (issue.loc.includes("target_lead_deg")) return issueWords(issue, LEAD_WORDS, "target_lead_deg");
      const target = issueTarget(issue.loc);
      if (target.kind === "param") return paramIssueText(target.name, issue, { spec: this.spec, design });
      return describeError(new ApiError(error.status, [issue]));
    }))].join("; ");
  }

  private apply(): void {
    if (!this.solved) return;
    const chosen = solvedValue(this.solved.response, this.spec.params);
    if ("error" in chosen) {
      this.setError(chosen.error);
      return;
    }
    if (this.store.state.params[chosen.name] !== chosen.value) this.store.setParam(chosen.name, chosen.value);
  }

  /** Show the answer in the current units, and whether it still fits (and is already in) the design. */
  refresh(design: DesignState): void {
    const solved = this.solved;
    setHidden(this.results, solved === null);
    if (!solved) {
      setProp(this.applyButton, "disabled", true);
      return;
    }
    const { response } = solved;
    const angular = response.solve_for === "w_r_rad_s";
    setText(this.valueLabel, angular ? `ω_r (${unitLabel(design.units)})` : "γ");
    const value = response.value;
    setText(this.cells.value, formatNumber(angular && value !== null ? radSToDisplay(value, design.units) : value, 5));
    this.cells.value.title = angular ? `${formatNumber(value, 6)} rad/s` : "";
    setText(this.cells.lead_deg, formatNumber(response.lead_deg, 4));
    setText(this.cells.phase_margin_deg, formatNumber(response.phase_margin_deg, 4));
    const fits = sameParamsExcept(solved.params, design.params, response.solve_for) &&
      solved.plantKey === this.plantKey();
    const chosen = solvedValue(response, this.spec.params);
    const applied = fits && !("error" in chosen) && design.params[chosen.name] === chosen.value;
    setProp(this.applyButton, "disabled", !fits || applied);
    setText(this.status, !fits ? "the design changed since this solve: solve again" : applied ? "applied" : "");
  }
}
