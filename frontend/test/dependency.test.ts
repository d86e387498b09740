import { describe, expect, it } from "vitest";
import { contextKey, DependencyMap, mergeAnalysis, singleChangedParam } from "../src/dependency";
import type { AnalyzeRequest, AnalyzeResponse, AnalyzeResult } from "../src/types";
import { NO_MARGINS, RESULT_REST } from "./fixtures";

const request = (params: Record<string, number | boolean>, plant: AnalyzeRequest["plant"] = { kind: "stage" }): AnalyzeRequest => ({
  plant, grid: { f_min_hz: 1, f_max_hz: 10, points: 3 }, harmonics: 3,
  controllers: ["pid", "pi2d", "cglp_pi2d"].map((preset) => ({ preset, params })),
});

const result = (id: string, value: number): AnalyzeResult => ({
  id, name: id, gain_scale: 1, df: { re: [value], im: [0] }, hosidf: {}, loop: { re: [value], im: [0] },
  margins: NO_MARGINS, ...RESULT_REST,
});

describe("dependency learning", () => {
  it("finds the single changed parameter", () => {
    expect(singleChangedParam(request({ a: 1, b: 2 }), request({ a: 1, b: 3 }))).toBe("b");
    expect(singleChangedParam(request({ a: 1, b: 2 }), request({ a: 2, b: 3 }))).toBeNull();
    expect(singleChangedParam(request({ a: 1 }), request({ a: 1 }))).toBeNull();
    expect(singleChangedParam(request({ a: 1 }), request({ a: 2 }, { kind: "tf", num: [1], den: [1, 1], delay_s: 0 })))
      .toBeNull();
  });

  it("learns which controllers a parameter enters and asks only for those while the rest is fixed", () => {
    const map = new DependencyMap();
    map.learn(request({ w_r: 1, k: 1 }), ["p", "q", "r1"], request({ w_r: 2, k: 1 }), ["p", "q", "r2"]);
    expect(map.needed(request({ w_r: 2, k: 1 }), request({ w_r: 3, k: 1 }))).toEqual(["cglp_pi2d"]);
    // another parameter: unknown, so everything
    expect(map.needed(request({ w_r: 2, k: 1 }), request({ w_r: 2, k: 2 }))).toBeNull();
    // the same parameter after another one moved: the controllers it enters are the same
    expect(map.needed(request({ w_r: 2, k: 5 }), request({ w_r: 3, k: 5 }))).toEqual(["cglp_pi2d"]);
    expect(contextKey(request({ w_r: 2, k: 1 }), "w_r")).toBe(contextKey(request({ w_r: 9, k: 7 }), "w_r"));
    // what a grab of the w_r slider gets ready for, before any drag step
    expect(map.of(request({ w_r: 7, k: 3 }), "w_r")).toEqual(["cglp_pi2d"]);
    expect(map.of(request({ w_r: 7, k: 3 }), "k")).toBeNull();
  });

  it("keeps what it learned apart for other switches, plants and shown controllers", () => {
    const map = new DependencyMap();
    map.learn(request({ w_r: 1, normalize: true }), ["p", "q", "r1"], request({ w_r: 2, normalize: true }),
      ["p", "q", "r2"]);
    expect(map.needed(request({ w_r: 2, normalize: true }), request({ w_r: 3, normalize: true }))).toEqual(["cglp_pi2d"]);
    expect(map.needed(request({ w_r: 2, normalize: false }), request({ w_r: 3, normalize: false }))).toBeNull();
    const tf: AnalyzeRequest["plant"] = { kind: "tf", num: [1], den: [1, 1], delay_s: 0 };
    expect(map.needed(request({ w_r: 2, normalize: true }, tf), request({ w_r: 3, normalize: true }, tf))).toBeNull();
    const withoutPid = (params: Record<string, number | boolean>) => {
      const full = request(params);
      return { ...full, controllers: full.controllers.slice(1) };
    };
    expect(map.needed(withoutPid({ w_r: 2, normalize: true }), withoutPid({ w_r: 3, normalize: true }))).toBeNull();
  });

  it("asks for no controller when the drag comes back onto the design the last answer describes", () => {
    const map = new DependencyMap();
    expect(map.needed(request({ w_r: 2, k: 1 }), request({ w_r: 2, k: 1 }))).toEqual([]);
    // not learned, nor the same: everything
    expect(map.needed(request({ w_r: 2, k: 1 }), request({ w_r: 3, k: 1 }))).toBeNull();
  });

  it("merges a partial answer into the full one, keeping the order", () => {
    const base: AnalyzeResponse = { freq_hz: [1], results: [result("pid", 1), result("pi2d", 2), result("cglp_pi2d", 3)] };
    const merged = mergeAnalysis(base, { freq_hz: [1], results: [result("cglp_pi2d", 30)] });
    expect(merged.results.map((r) => r.df.re[0])).toEqual([1, 2, 30]);
    expect(base.results[2].df.re[0]).toBe(3);
  });
});
