import { describe, expect, it } from "vitest";
import { errorIssues, ApiError, parseErrorBody } from "../src/api";
import { formatFrequency, issueWords, paramValueProblem, paramWords, withPrefix } from "../src/messages";
import { scenarioWords } from "../src/scenariofields";
import { defaultDesign, specFromPresets, type DesignState } from "../src/state";
import { routeIssues } from "../src/ui/issues";
import { PRESETS } from "./fixtures";

const spec = specFromPresets(PRESETS);
const defaults = defaultDesign(spec);
const context = (design: DesignState = defaults, hasParam = (name: string) => name in spec.params) =>
  ({ spec, design, hasParam });

describe("routeIssues", () => {
  it("puts each issue next to the control its loc names, the rest in the banner, each message once", () => {
    const routed = routeIssues([
      ["analyze", [{ loc: ["body", "controllers", 7, "params", "w_r_rad_s"], msg: "too small" },
        { loc: ["body", "plant", "den"], msg: "bad den" }]],
      ["sine", [{ loc: ["body", "plant", "num"], msg: "bad den" },
        { loc: ["body", "scenario", "freq_hz"], msg: "Input should be greater than 0", type: "greater_than",
          ctx: { gt: 0 } },
        { loc: ["body", "scenario"], msg: "whole scenario" },
        { loc: ["body", "controllers", 0, "params", "nope"], msg: "unknown" }, { loc: [], msg: "server down" }]],
    ], context(defaults, (name) => name === "w_r_rad_s"));
    expect([...routed.params]).toEqual([["w_r_rad_s", "ω_r: too small"]]);
    expect(routed.plant).toBe("bad den");
    expect([...routed.scenarioFields]).toEqual([["sineFreqHz", "sine frequency must be > 0 Hz"]]);
    expect(routed.scenario).toBe("whole scenario");
    expect(routed.general).toBe("body.controllers.0.params.nope: unknown; server down");
  });

  it("has nothing to show without issues", () => {
    expect(routeIssues([["analyze", []], ["step", []]], context())).toEqual({ params: new Map(), plant: null,
      scenarioFields: new Map(), scenario: null, general: null });
  });

  it("words an out-of-range parameter with its label and bound in the display unit, Hz or rad/s", () => {
    const design = { ...defaults, params: { ...defaults.params, w_r_rad_s: 2e6 } };
    const issue = { loc: ["body", "controllers", 7, "params", "w_r_rad_s"],
      msg: "w_r_rad_s = 2000000.0 is outside [0.01, 1e+06] rad/s", type: "value_error" };
    const inHz = routeIssues([["analyze", [issue]]], context(design));
    expect(inHz.params.get("w_r_rad_s")).toBe("ω_r must be ≤ 159.2 kHz");
    const inRadS = routeIssues([["analyze", [issue]]], context({ ...design, units: "rad_s" }));
    expect(inRadS.params.get("w_r_rad_s")).toBe("ω_r must be ≤ 1e+6 rad/s");
    const low = { ...defaults, params: { ...defaults.params, w_r_rad_s: 1e-3 } };
    expect(routeIssues([["analyze", [issue]]], context(low)).params.get("w_r_rad_s")).toBe("ω_r must be ≥ 1.592 mHz");
  });

  it("words a scenario's pydantic bound with the field's label and unit, the duration by the plot that asked", () => {
    const routed = routeIssues([
      ["sine", [{ loc: ["body", "scenario", "freq_hz"], msg: "Input should be less than or equal to 500000",
        type: "less_than_equal", ctx: { le: 500000 } }]],
      ["noise", [{ loc: ["body", "scenario", "duration_s"], msg: "Input should be less than or equal to 3600",
        type: "less_than_equal", ctx: { le: 3600 } },
      { loc: ["body", "noise_rms_um"], msg: "Input should be greater than or equal to 0", type: "greater_than_equal",
        ctx: { ge: 0 } }]],
    ], context());
    expect(routed.scenarioFields.get("sineFreqHz")).toBe("sine frequency must be ≤ 500 kHz");
    expect(routed.scenarioFields.get("noiseDurationS")).toBe("noise duration must be ≤ 3600 s");
    expect(routed.scenarioFields.get("measurementNoiseUm")).toBe("measurement noise RMS must be ≥ 0 nm");
    expect(routed.general).toBeNull();
  });
});

describe("messages", () => {
  it("write frequencies with SI prefixes in Hz, plainly in rad/s", () => {
    expect(withPrefix(159154.94, "Hz")).toBe("159.2 kHz");
    expect(withPrefix(0.00159155, "Hz")).toBe("1.592 mHz");
    expect(withPrefix(1000, "Hz")).toBe("1 kHz");
    expect(withPrefix(0.5, "Hz")).toBe("0.5 Hz");
    expect(withPrefix(2.5e6, "Hz")).toBe("2.5 MHz");
    expect(formatFrequency(2 * Math.PI * 209, "hz")).toBe("209 Hz");
    expect(formatFrequency(1317, "rad_s")).toBe("1317 rad/s");
  });

  it("the client's check of a parameter uses the API's bounds in the UI's words", () => {
    expect(paramValueProblem("w_r_rad_s", PRESETS.params.w_r_rad_s, 2e6, "hz")).toBe("ω_r must be ≤ 159.2 kHz");
    expect(paramValueProblem("gamma", PRESETS.params.gamma, 1.5, "hz")).toBe("γ must be ≤ 0.99");
    expect(paramValueProblem("k_p", PRESETS.params.k_p, 3, "hz")).toBeNull();
  });

  it("keep an unbounded message, with the API's name replaced by the label", () => {
    const words = paramWords("w_r_rad_s", PRESETS.params.w_r_rad_s, "hz");
    expect(issueWords({ loc: [], msg: "w_r_rad_s must be a number", type: "value_error" }, words, "w_r_rad_s"))
      .toBe("ω_r must be a number");
    expect(issueWords({ loc: [], msg: "x", type: "finite_number" }, words)).toBe("ω_r must be a finite number");
  });

  it("write nm entries of µm values, and µm or V after the target", () => {
    expect(scenarioWords("quantizationUm", { target: "reference" }).format(0.1)).toBe("100 nm");
    expect(scenarioWords("sineAmplitude", { target: "disturbance" }).format(2)).toBe("2 V");
    expect(scenarioWords("sineAmplitude", { target: "reference" }).format(2)).toBe("2 µm");
  });
});

describe("errorIssues", () => {
  it("keeps the API's issues, and makes one of any other failure", () => {
    const issue = { loc: ["body", "plant"], msg: "no" };
    expect(errorIssues(new ApiError(422, [issue]))).toEqual([issue]);
    expect(errorIssues(new ApiError(500, [], "boom"))).toEqual([{ loc: [], msg: "boom" }]);
    expect(errorIssues(new TypeError("Failed to fetch"))).toEqual([
      { loc: [], msg: "cannot reach the ResetLab server (Failed to fetch)" }]);
  });

  it("reads pydantic's bounds from a 422 body", () => {
    const body = JSON.stringify({ detail: [{ loc: ["body", "scenario", "freq_hz"], msg: "Input should be …",
      type: "less_than_equal", ctx: { le: 500000 } }] });
    expect(parseErrorBody(422, body)[0].ctx).toEqual({ le: 500000 });
  });
});
