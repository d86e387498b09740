// Which controllers a parameter enters, learned from the API's own answers, so a drag asks only for those.
//
// When two successive full analyses differ in exactly one parameter, the controllers whose analysed response
// (fingerprint) changed are the ones it enters. That is a matter of the presets' structure, not of the other
// parameters' values, so it holds for any values of those; switches (booleans such as `normalize`), plant, grid,
// harmonics and controllers stay part of the context.

import type { AnalyzeRequest, AnalyzeResponse } from "./types";

type Params = Record<string, number | boolean | string>;

/** The one parameter whose value differs between two requests for the same plant and grid, else null. */
export function singleChangedParam(before: AnalyzeRequest, after: AnalyzeRequest): string | null {
  if (JSON.stringify([before.plant, before.grid, before.harmonics]) !==
      JSON.stringify([after.plant, after.grid, after.harmonics])) return null;
  const ids = (request: AnalyzeRequest) => request.controllers.map((c) => c.preset).join();
  if (ids(before) !== ids(after)) return null;
  if (triggersOf(before) !== triggersOf(after)) return null;
  const paramsOf = (request: AnalyzeRequest): Params => request.controllers[0]?.params ?? {};
  if (!before.controllers.every((c) => JSON.stringify(c.params) === JSON.stringify(paramsOf(before)))) return null;
  if (!after.controllers.every((c) => JSON.stringify(c.params) === JSON.stringify(paramsOf(after)))) return null;
  const a = paramsOf(before);
  const b = paramsOf(after);
  const names = new Set([...Object.keys(a), ...Object.keys(b)]);
  const changed = [...names].filter((name) => a[name] !== b[name]);
  return changed.length === 1 ? changed[0] : null;
}

const triggersOf = (request: AnalyzeRequest): string =>
  JSON.stringify(request.controllers.map((c) => c.reset_trigger ?? null));

/** When two requests differ only in controllers' reset triggers: those controllers (a trigger enters only its own
 * controller), else null. */
export function triggerChanges(before: AnalyzeRequest, after: AnalyzeRequest): string[] | null {
  if (before.controllers.length !== after.controllers.length || triggersOf(before) === triggersOf(after)) return null;
  const strip = (request: AnalyzeRequest) =>
    JSON.stringify({ ...request, controllers: request.controllers.map((c) => ({ ...c, reset_trigger: null })) });
  if (strip(before) !== strip(after)) return null;
  return after.controllers.filter((c, i) => JSON.stringify(c.reset_trigger ?? null) !==
    JSON.stringify(before.controllers[i].reset_trigger ?? null)).map((c) => c.preset);
}

/** What the dependencies of `param` hold for: the request without the values of numeric parameters. */
export function contextKey(request: AnalyzeRequest, param: string): string {
  const switches = Object.entries(request.controllers[0]?.params ?? {}).filter(([, value]) => typeof value !== "number");
  return JSON.stringify([param, request.plant, request.grid, request.harmonics,
    request.controllers.map((c) => c.preset), switches]);
}

/** Replace the results of `base` by those in `partial` (same grid), keeping the order of `base`. */
export function mergeAnalysis(base: AnalyzeResponse, partial: AnalyzeResponse): AnalyzeResponse {
  const fresh = new Map(partial.results.map((result) => [result.id, result]));
  return { ...base, results: base.results.map((result) => fresh.get(result.id) ?? result) };
}

export class DependencyMap {
  private readonly dependents = new Map<string, string[]>();

  /** Learn from two successive full analyses (their requests and controller fingerprints). */
  learn(before: AnalyzeRequest, beforePrints: string[], after: AnalyzeRequest, afterPrints: string[]): void {
    const param = singleChangedParam(before, after);
    if (param === null || beforePrints.length !== afterPrints.length) return;
    const ids = after.controllers.map((c) => c.preset);
    const changed = ids.filter((_id, i) => beforePrints[i] !== afterPrints[i]);
    this.dependents.set(contextKey(after, param), changed);
  }

  /**
   * Controllers that `next` must ask for, given `previous` was answered in full; null means all of them, none
   * ([]) that `next` is `previous` (a drag back onto the value the plots show).
   */
  needed(previous: AnalyzeRequest, next: AnalyzeRequest): string[] | null {
    if (JSON.stringify(previous) === JSON.stringify(next)) return [];
    const triggers = triggerChanges(previous, next);
    if (triggers !== null) return triggers;
    const param = singleChangedParam(previous, next);
    if (param === null) return null;
    return this.of(next, param);
  }

  /** The controllers of `request` that `param` enters, when learned (null: not known). */
  of(request: AnalyzeRequest, param: string): string[] | null {
    const known = this.dependents.get(contextKey(request, param));
    return known && known.length > 0 ? known : null;
  }
}
