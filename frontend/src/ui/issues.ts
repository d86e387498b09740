// API validation issues shown next to the controls that caused them, in the UI's words (the control's label, the
// display unit): a parameter's row, a scenario field (or the scenario panel), the plant panel, or the general
// banner.

import { issueTarget } from "../api";
import { issueWords, paramValueProblem, paramWords } from "../messages";
import { scenarioWords, type ScenarioField } from "../scenariofields";
import type { DesignSpec, DesignState } from "../state";
import type { ValidationIssue } from "../types";
import { setHidden, setText } from "./dom";

export interface RoutedIssues {
  params: Map<string, string>;
  plant: string | null;
  /** Messages of scenario fields, and of the scenario as a whole. */
  scenarioFields: Map<ScenarioField, string>;
  scenario: string | null;
  general: string | null;
}

/** What the wording needs: the parameters' specs and the design the issue was about (units, values, target). */
export interface IssueContext {
  spec: DesignSpec;
  design: DesignState;
  /** Whether the parameter panel has a row for a parameter. */
  hasParam(name: string): boolean;
}

/**
 * A parameter's issue in the UI's words: a value outside the parameter's bounds is refused with the bound in the
 * display unit ("ω_r must be ≤ 159.2 kHz"), as the panel's own check words it; any other message names the label.
 */
export function paramIssueText(name: string, issue: ValidationIssue, context: Pick<IssueContext, "spec" | "design">):
  string {
  const spec = context.spec.params[name];
  const value = context.design.params[name];
  if (spec && typeof value === "number") {
    const problem = paramValueProblem(name, spec, value, context.design.units);
    if (problem) return problem;
  }
  return issueWords(issue, paramWords(name, spec, context.design.units), name);
}

/** Where each issue goes, and its message; `lists` are [source, issues] (source: the request channel). */
export function routeIssues(lists: Iterable<readonly [string, ValidationIssue[]]>, context: IssueContext):
  RoutedIssues {
  const params = new Map<string, string>();
  const scenarioFields = new Map<ScenarioField, string>();
  const plant: string[] = [];
  const scenario: string[] = [];
  const general: string[] = [];
  for (const [source, list] of lists) {
    for (const issue of list) {
      const target = issueTarget(issue.loc, source);
      if (target.kind === "param" && context.hasParam(target.name)) {
        params.set(target.name, paramIssueText(target.name, issue, context));
      } else if (target.kind === "plant") {
        plant.push(issue.msg);
      } else if (target.kind === "scenario" && target.field !== null) {
        scenarioFields.set(target.field, issueWords(issue, scenarioWords(target.field, context.design.scenario)));
      } else if (target.kind === "scenario") {
        scenario.push(issue.msg);
      } else {
        general.push(issue.loc.length ? `${issue.loc.join(".")}: ${issue.msg}` : issue.msg);
      }
    }
  }
  const joined = (messages: string[]) => (messages.length ? [...new Set(messages)].join("; ") : null);
  return { params, plant: joined(plant), scenarioFields, scenario: joined(scenario), general: joined(general) };
}

export interface IssueTargets {
  params: { hasRow(name: string): boolean; setServerErrors(errors: Map<string, string>): void };
  plant: { setServerError(message: string | null): void };
  scenario: { setServerErrors(fields: Map<ScenarioField, string>, general: string | null): void };
  banner: HTMLElement;
}

/** The current issues of each source (a request channel), all shown at once. */
export class IssueBoard<Source extends string> {
  private readonly issues = new Map<Source, ValidationIssue[]>();

  constructor(private readonly targets: IssueTargets, private readonly spec: DesignSpec,
    private readonly design: () => DesignState) {}

  set(source: Source, issues: ValidationIssue[]): void {
    this.issues.set(source, issues);
    this.show();
  }

  /** Word the issues again (e.g. after a change of the display unit). */
  show(): void {
    const routed = routeIssues(this.issues.entries(), { spec: this.spec, design: this.design(),
      hasParam: (name) => this.targets.params.hasRow(name) });
    this.targets.params.setServerErrors(routed.params);
    this.targets.plant.setServerError(routed.plant);
    this.targets.scenario.setServerErrors(routed.scenarioFields, routed.scenario);
    setHidden(this.targets.banner, routed.general === null);
    setText(this.targets.banner, routed.general ?? "");
  }

  /** Forget issues that no longer describe the design (e.g. about a plant that was replaced). */
  drop(stale: (issue: ValidationIssue, source: Source) => boolean): void {
    for (const [source, list] of this.issues) this.issues.set(source, list.filter((issue) => !stale(issue, source)));
    this.show();
  }
}
