import { describe, expect, it } from "vitest";
import {
  checkFlag, checkRows, closedLoopOf, dfErrorCurve, isResetResult, largestDifference, parseFrequencyList,
  pseudoSensitivityCurve, sameParamsExcept, solvedValue, worstDeviation,
} from "../src/closedloop";
import type { AnalyzeResult, ClosedLoop, ClosedLoopCheckPoint, ClosedLoopCheckResponse } from "../src/types";
import { NO_MARGINS, PRESETS, RESULT_REST } from "./fixtures";

const zero = { re: [0, 0], im: [0, 0] };

function result(id: string, reset: boolean, closed?: Partial<ClosedLoop>): AnalyzeResult {
  return {
    id, name: id, gain_scale: 1, df: { re: [1, 1], im: [0, 0] },
    hosidf: { "3": reset ? { re: [0.1, 0.2], im: [0, 0] } : zero },
    loop: { re: [1, 0], im: [0, 1] }, // |1/(1+L)|: 1/2 and 1/√2
    margins: NO_MARGINS, ...RESULT_REST,
    closed_loop: closed ? { e1: { re: [0.5, 0.5], im: [0, 0.5] }, harmonics: {}, pseudo_sensitivity_db: [-5, null],
      resets_per_period: [2, 2], assumption: "two resets per period", ...closed } : undefined,
  };
}

const point = (over: Partial<ClosedLoopCheckPoint>): ClosedLoopCheckPoint => ({
  freq_hz: 150, predicted_peak_db: 8.4, simulated_peak_db: 8.9, deviation_db: 0.5, resets_per_period: 2,
  resets_as_assumed: true, stable: true, predicted_harmonics: {}, simulated_harmonics: {}, sim_freq_hz: 150,
  converged: true, settled_s: 1, residual: 0, orbit_samples: 200, ...over,
});

describe("frequency list of the check", () => {
  it("accepts commas, spaces and semicolons and drops repeats", () => {
    expect(parseFrequencyList("150, 300")).toEqual({ values: [150, 300] });
    expect(parseFrequencyList(" 5 20;50,,150 150 ")).toEqual({ values: [5, 20, 50, 150] });
    expect(parseFrequencyList("300 5 150 5")).toEqual({ values: [5, 150, 300] }); // as the route takes them
  });

  it("refuses empty lists, non-numbers, non-positive values and too many frequencies", () => {
    expect(parseFrequencyList("  ")).toHaveProperty("error");
    expect(parseFrequencyList("5, abc")).toEqual({ error: "“abc” is not a positive frequency (Hz)" });
    expect(parseFrequencyList("0")).toHaveProperty("error");
    expect(parseFrequencyList("-3")).toHaveProperty("error");
    expect(parseFrequencyList(Array.from({ length: 13 }, (_, i) => i + 1).join(","))).toHaveProperty("error");
  });
});

describe("closed-loop curves", () => {
  it("picks the reference or the disturbance harmonics", () => {
    const r = result("cglp_pi2d", true, {});
    r.closed_loop_disturbance = { ...r.closed_loop!, pseudo_sensitivity_db: [-40, -30] };
    expect(closedLoopOf(r, "reference")?.pseudo_sensitivity_db).toEqual([-5, null]);
    expect(closedLoopOf(r, "disturbance")?.pseudo_sensitivity_db).toEqual([-40, -30]);
    expect(closedLoopOf(result("pid", false), "reference")).toBeUndefined();
  });

  it("tells reset controllers from linear ones by their higher harmonics", () => {
    expect(isResetResult(result("cglp_pi2d", true))).toBe(true);
    expect(isResetResult(result("pid", false))).toBe(false);
  });

  it("takes the DF curve from E_1, else |1/(1+L)| for a reference", () => {
    const withE1 = dfErrorCurve(result("x", true, {}), "reference")!;
    expect(withE1[0]).toBeCloseTo(20 * Math.log10(0.5), 12);
    expect(withE1[1]).toBeCloseTo(20 * Math.log10(Math.SQRT1_2), 12);
    const without = dfErrorCurve(result("x", true), "reference")!;
    expect(without[0]).toBeCloseTo(20 * Math.log10(0.5), 12);
    expect(dfErrorCurve(result("x", true), "disturbance")).toBeNull();
  });

  it("turns non-finite S∞ into gaps and finds the largest gap to the DF curve", () => {
    expect(pseudoSensitivityCurve({ e1: zero, harmonics: {}, assumption: "",
      pseudo_sensitivity_db: [1, null, Number.NaN, -Infinity], resets_per_period: [2, 2, 2, 2] }))
      .toEqual([1, null, null, null]);
    expect(largestDifference([-5, 2, null], [-6, -1, 0])).toEqual({ index: 1, db: 3 });
    expect(largestDifference([null], [1])).toBeNull();
  });
});

describe("check results", () => {
  const response: ClosedLoopCheckResponse = {
    assumption: "two resets per period",
    target: "reference",
    results: [
      { id: "cglp_pi2d", name: "CgLp-PI²D", points: [point({ freq_hz: 300, deviation_db: -0.7 }), point({})] },
      { id: "c_hpf", name: "C(HPF)", points: [
        point({ freq_hz: 5, resets_as_assumed: false, resets_per_period: 6.02, deviation_db: 4.5 }),
        point({ freq_hz: 20, stable: false, simulated_peak_db: null, deviation_db: null, resets_per_period: null,
          resets_as_assumed: false })] },
    ],
  };

  it("flags points where the loop did not reset twice per period, or was unstable", () => {
    expect(checkFlag(point({}))).toBeNull();
    expect(checkFlag(point({ resets_as_assumed: false, resets_per_period: 6.0213 }))).toBe("≠ 2 resets/period (6.02)");
    expect(checkFlag(point({ resets_as_assumed: false, resets_per_period: null }))).toBe("≠ 2 resets/period");
    expect(checkFlag(point({ stable: false }))).toBe("unstable in simulation");
  });

  it("lists rows per controller in ascending frequency", () => {
    const rows = checkRows(response);
    expect(rows.map((row) => [row.id, row.point.freq_hz])).toEqual([
      ["cglp_pi2d", 150], ["cglp_pi2d", 300], ["c_hpf", 5], ["c_hpf", 20]]);
    expect(rows[2].flag).toMatch(/≠ 2 resets/);
  });

  it("summarises the largest |deviation| per controller, ignoring undefined points", () => {
    expect(worstDeviation(response)).toEqual(new Map([["cglp_pi2d", 0.7], ["c_hpf", 4.5]]));
  });
});

describe("design helper", () => {
  it("compares parameter sets except the solved one", () => {
    expect(sameParamsExcept({ a: 1, b: 2 }, { a: 1, b: 3 }, "b")).toBe(true);
    expect(sameParamsExcept({ a: 1, b: 2 }, { a: 2, b: 2 }, "b")).toBe(false);
    expect(sameParamsExcept({ a: 1 }, { a: 1, c: true })).toBe(false);
  });

  it("applies the solved value when it is within the parameter's range", () => {
    const params = { w_r_rad_s: 851.8, gamma: 0 };
    expect(solvedValue({ solve_for: "w_r_rad_s", value: 851.8, lead_deg: 11, phase_margin_deg: 29.7, params },
      PRESETS.params)).toEqual({ name: "w_r_rad_s", value: 851.8 });
    expect(solvedValue({ solve_for: "gamma", value: 1.5, lead_deg: 11, phase_margin_deg: 29.7,
      params: { gamma: 1.5 } }, PRESETS.params)).toEqual({ error: "gamma must be ≤ 0.99" });
  });
});
