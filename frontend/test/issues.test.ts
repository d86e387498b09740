import { describe, expect, it } from "vitest";
import { errorIssues, ApiError } from "../src/api";
import { routeIssues } from "../src/ui/issues";

describe("routeIssues", () => {
  it("puts each issue next to the control its loc names, the rest in the banner, each message once", () => {
    const routed = routeIssues([
      [{ loc: ["body", "controllers", 7, "params", "w_r_rad_s"], msg: "too small" },
        { loc: ["body", "plant", "den"], msg: "bad den" }],
      [{ loc: ["body", "plant", "num"], msg: "bad den" }, { loc: ["body", "scenario", "freq_hz"], msg: "> 0" },
        { loc: ["body", "controllers", 0, "params", "nope"], msg: "unknown" }, { loc: [], msg: "server down" }],
    ], (name) => name === "w_r_rad_s");
    expect([...routed.params]).toEqual([["w_r_rad_s", "too small"]]);
    expect(routed.plant).toBe("bad den");
    expect(routed.scenario).toBe("> 0");
    expect(routed.general).toBe("body.controllers.0.params.nope: unknown; server down");
  });

  it("has nothing to show without issues", () => {
    expect(routeIssues([[], []], () => true)).toEqual({ params: new Map(), plant: null, scenario: null, general: null });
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
});
