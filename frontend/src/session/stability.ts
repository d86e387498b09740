// The H_β stability test of a committed design (POST /api/stability, never during a drag). No DOM.

import { ApiError, issueText, type api } from "../api";
import { FRF_NO_TIME_MODEL, USE_A_MODEL, type DesignState } from "../state";
import type { StabilityResult } from "../types";
import { designKey, stabilityRequest } from "./requests";

/** What the stability column shows: verdicts, an error for all rows (e.g. FRF plant), or nothing yet. */
export type StabilityView =
  | { kind: "results"; results: StabilityResult[] }
  | { kind: "error"; text: string; title: string }
  | { kind: "pending" };

export interface StabilityOutput {
  show(view: StabilityView): void;
  /** The verdicts shown describe another design (dimmed) or this one. */
  stale(stale: boolean): void;
  busy(busy: boolean): void;
}

export class StabilityTests {
  private abort: AbortController | null = null;
  /** The design (designKey) the verdicts shown, or being computed, are for. */
  private key = "";

  constructor(private readonly controllerIds: readonly string[], private readonly client: Pick<typeof api, "stability">,
    private readonly output: StabilityOutput) {}

  /** Test `design` unless its verdicts are shown or on their way; a FRF plant has no model to test. */
  request(design: DesignState): void {
    const key = designKey(design);
    if (key === this.key) {
      this.output.stale(false);
      return;
    }
    this.key = key;
    this.abort?.abort();
    if (design.plant.kind === "frd") {
      this.abort = null;
      this.output.busy(false);
      this.output.show({ kind: "error", text: "needs a model",
        title: `The H_β stability test needs a state-space model of the plant; ${FRF_NO_TIME_MODEL} (${USE_A_MODEL}).` });
      return;
    }
    const abort = new AbortController();
    this.abort = abort;
    this.output.stale(true);
    this.output.busy(true);
    this.client.stability(stabilityRequest(this.controllerIds, design), abort.signal).then(
      (response) => this.output.show({ kind: "results", results: response.results }),
      (error: unknown) => {
        if (abort.signal.aborted) return;
        this.key = ""; // allow a retry on the next commit
        const view: StabilityView = error instanceof ApiError && error.status === 422 &&
          error.issues.some((issue) => issue.loc.includes("plant"))
          ? { kind: "error", text: "needs a model", title: error.issues.map((issue) => issue.msg).join("; ") }
          : { kind: "error", text: "test failed", title: issueText(error) };
        this.output.show(view);
      },
    ).finally(() => {
      if (this.abort === abort) {
        this.abort = null;
        this.output.busy(false);
      }
    });
  }

  /** During a drag the verdicts describe the design before it: dim them until the release re-tests. */
  markStale(design: DesignState): void {
    this.output.stale(designKey(design) !== this.key);
  }
}
