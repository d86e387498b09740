import { describe, expect, it } from "vitest";
import {
  fieldLabel, fieldRange, parseTuneField, sameParamsExceptTuned, scatterData, TUNE_FIELDS, tunedValues, tuneIssueText,
  tuneSummary,
} from "../src/tune";
import type { TunePoint, TuneStatus } from "../src/types";

const field = (name: string) => TUNE_FIELDS.find((f) => f.name === name)!;
const point = (w: number, gamma: number, feasible: boolean): TunePoint =>
  ({ w_r_rad_s: w, gamma, rms: 1e-3, phase_margin_deg: feasible ? 30 : 10, feasible });

describe("tuning form", () => {
  it("has the API's defaults", () => {
    expect(Object.fromEntries(TUNE_FIELDS.map((f) => [f.name, f.value]))).toEqual(
      { pm_floor_deg: 25, rms: 0.01, duration_s: 10, seed: 0, maxiter: 8, popsize: 6 });
  });

  it("checks numbers, integers and the (exclusive) bounds", () => {
    expect(parseTuneField(field("maxiter"), "1")).toEqual({ value: 1 });
    expect(parseTuneField(field("maxiter"), "1.5")).toHaveProperty("error");
    expect(parseTuneField(field("maxiter"), "21")).toHaveProperty("error");
    expect(parseTuneField(field("popsize"), "2")).toHaveProperty("error");
    expect(parseTuneField(field("rms"), "0")).toHaveProperty("error"); // exclusive minimum
    expect(parseTuneField(field("rms"), "1000")).toEqual({ value: 1000 });
    expect(parseTuneField(field("pm_floor_deg"), "90")).toHaveProperty("error");
    expect(parseTuneField(field("duration_s"), "")).toHaveProperty("error");
    expect(parseTuneField(field("duration_s"), "abc")).toHaveProperty("error");
  });
});

describe("the tuner's words", () => {
  it("labels fields with their units and states their ranges", () => {
    expect(TUNE_FIELDS.map(fieldLabel)).toEqual(
      ["PM floor (°)", "disturbance rms (V)", "duration (s)", "seed", "maxiter", "popsize"]);
    expect(fieldRange(field("pm_floor_deg"))).toBe("greater than 0° and less than 90°");
    expect(fieldRange(field("duration_s"))).toBe("from 1 s to 30 s");
    expect(fieldRange(field("rms"))).toBe("greater than 0 V and at most 1000 V");
    expect(fieldRange(field("maxiter"))).toBe("a whole number from 1 to 20");
  });

  it("refuses a PM floor outside (0°, 90°) naming the label, the unit and the value", () => {
    expect(parseTuneField(field("pm_floor_deg"), "-5"))
      .toEqual({ error: "PM floor must be greater than 0° and less than 90°, not -5°" });
    expect(parseTuneField(field("pm_floor_deg"), "0")).toHaveProperty("error");
    expect(parseTuneField(field("pm_floor_deg"), "0.5")).toEqual({ value: 0.5 });
    expect(parseTuneField(field("duration_s"), "40")).toEqual({ error: "duration must be from 1 s to 30 s, not 40 s" });
    expect(parseTuneField(field("maxiter"), "2.5")).toEqual({ error: "maxiter must be a whole number from 1 to 20, not 2.5" });
  });

  it("puts the server's 422 for a field in the form's words", () => {
    expect(tuneIssueText(field("pm_floor_deg"), "Input should be greater than 0"))
      .toBe("PM floor must be greater than 0° and less than 90°");
    expect(tuneIssueText(field("seed"), "Input should be a valid integer")).toBe("seed must be a whole number from 0 to 4294967295");
    expect(tuneIssueText(field("rms"), "tuning simulates the loop")).toBe("disturbance rms: tuning simulates the loop");
  });

  it("sums a stopped job up by how it stopped and what it found", () => {
    const status = (over: Partial<TuneStatus>): TuneStatus => ({
      status: "done", progress: 1, trajectory: [point(600, 0.1, true), point(700, 0.2, false)], best: null,
      baseline: null, params: null, message: "", reasons: [], outcome: null, stop_reason: null,
      active_constraints: [], baseline_pm_shortfall_deg: null, error: null, ...over,
    });
    expect(tuneSummary(status({ outcome: "feasible_found", stop_reason: "iteration_limit" }), "4"))
      .toBe("done in 4 s: 2 designs; iteration limit reached, a feasible design found (the baseline is not)");
    expect(tuneSummary(status({ status: "cancelled", outcome: "baseline_kept", stop_reason: "cancelled" }), "2"))
      .toBe("cancelled after 2 s: 2 designs; the baseline is kept");
    expect(tuneSummary(status({}), "1")).toBe("done in 1 s: 2 designs");
  });
});

describe("scatter data", () => {
  it("sorts by ω_r, splits feasible / infeasible and marks best and baseline", () => {
    const best = point(600, 0.1, true);
    const baseline = point(1317, 0, false);
    const data = scatterData([point(4000, 0.4, false), best, point(300, 0.3, true), baseline], best, baseline, "rad_s");
    expect(data.x).toEqual([300, 600, 1317, 4000]);
    expect(data.feasible).toEqual([0.3, 0.1, null, null]);
    expect(data.infeasible).toEqual([null, null, 0, 0.4]);
    expect(data.best).toEqual([null, 0.1, null, null]);
    expect(data.baseline).toEqual([null, null, 0, null]);
  });

  it("converts ω_r to Hz and adds best/baseline missing from the trajectory", () => {
    const baseline = point(2 * Math.PI * 200, 0, false);
    const data = scatterData([point(2 * Math.PI * 100, 0.2, true)], null, baseline, "hz");
    expect(data.x.map((x) => Math.round(x))).toEqual([100, 200]);
    expect(data.baseline).toEqual([null, 0]);
    expect(data.best).toEqual([null, null]);
  });
});

describe("applying a tuned design", () => {
  it("fits a design that differs only in ω_r and γ", () => {
    const a = { k_p: 3.49, w_r_rad_s: 1317, gamma: 0 };
    expect(sameParamsExceptTuned(a, { ...a, w_r_rad_s: 600, gamma: 0.1 })).toBe(true);
    expect(sameParamsExceptTuned(a, { ...a, k_p: 4 })).toBe(false);
  });

  it("rounds to six digits inside the parameters' bounds", () => {
    const bounds = { w_r_rad_s: { min: 0.01, max: 1e6 }, gamma: { min: -0.99, max: 0.99 } };
    expect(tunedValues(point(653.6861871038061, 0.06918303172915496, true), bounds))
      .toEqual({ w_r_rad_s: 653.686, gamma: 0.069183 });
    expect(tunedValues(point(2e6, 1.2, true), bounds)).toEqual({ w_r_rad_s: 1e6, gamma: 0.99 });
  });
});
