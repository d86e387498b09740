// API validation issues shown next to the controls that caused them: a parameter's row, the plant or scenario
// panel, or the general banner.

import { issueTarget } from "../api";
import type { ValidationIssue } from "../types";
import { setHidden, setText } from "./dom";

export interface RoutedIssues {
  params: Map<string, string>;
  plant: string | null;
  scenario: string | null;
  general: string | null;
}

/** Where each issue goes (`hasParam`: whether the parameter panel has a row for it); repeated messages once. */
export function routeIssues(lists: Iterable<ValidationIssue[]>, hasParam: (name: string) => boolean): RoutedIssues {
  const params = new Map<string, string>();
  const plant: string[] = [];
  const scenario: string[] = [];
  const general: string[] = [];
  for (const list of lists) {
    for (const issue of list) {
      const target = issueTarget(issue.loc);
      if (target.kind === "param" && hasParam(target.name)) params.set(target.name, issue.msg);
      else if (target.kind === "plant") plant.push(issue.msg);
      else if (target.kind === "scenario") scenario.push(issue.msg);
      else general.push(issue.loc.length ? `${issue.loc.join(".")}: ${issue.msg}` : issue.msg);
    }
  }
  const joined = (messages: string[]) => (messages.length ? [...new Set(messages)].join("; ") : null);
  return { params, plant: joined(plant), scenario: joined(scenario), general: joined(general) };
}

export interface IssueTargets {
  params: { hasRow(name: string): boolean; setServerErrors(errors: Map<string, string>): void };
  plant: { setServerError(message: string | null): void };
  scenario: { setServerError(message: string | null): void };
  banner: HTMLElement;
}

/** The current issues of each source (a request channel), all shown at once. */
export class IssueBoard<Source extends string> {
  private readonly issues = new Map<Source, ValidationIssue[]>();

  constructor(private readonly targets: IssueTargets) {}

  set(source: Source, issues: ValidationIssue[]): void {
    this.issues.set(source, issues);
    const routed = routeIssues(this.issues.values(), (name) => this.targets.params.hasRow(name));
    this.targets.params.setServerErrors(routed.params);
    this.targets.plant.setServerError(routed.plant);
    this.targets.scenario.setServerError(routed.scenario);
    setHidden(this.targets.banner, routed.general === null);
    setText(this.targets.banner, routed.general ?? "");
  }

  /** Forget issues that no longer describe the design (e.g. about a plant that was replaced). */
  drop(stale: (issue: ValidationIssue) => boolean): void {
    for (const [source, list] of this.issues) this.set(source, list.filter((issue) => !stale(issue)));
  }
}
