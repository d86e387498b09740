import { describe, expect, it } from "vitest";
import { LruCache } from "../src/memo";
import { controllerFingerprint, hashString } from "../src/simcache";
import type { AnalyzeResult, SimulationResult } from "../src/types";
import { METRICS, NO_MARGINS, RESULT_REST } from "./fixtures";

const result = (id: string, re: number[], gainScale = 1): AnalyzeResult => ({
  id, name: id, gain_scale: gainScale, df: { re, im: re.map((v) => -v) }, hosidf: { "3": { re, im: re } },
  loop: { re, im: re }, margins: NO_MARGINS, ...RESULT_REST,
});

const simulation = (id: string): SimulationResult => ({
  id, name: id, stable: true, gain_scale: 1, t_s: [0], e: [0], y: [0], u: [0], cumulative_psd: { freq_hz: [], value: [] },
  metrics: METRICS,
});

describe("controller fingerprints", () => {
  it("are equal for identical responses and differ for any change", () => {
    expect(controllerFingerprint(result("pid", [1, 2]))).toBe(controllerFingerprint(result("pid", [1, 2])));
    expect(controllerFingerprint(result("pid", [1, 2]))).not.toBe(controllerFingerprint(result("pid", [1, 2.000001])));
    expect(controllerFingerprint(result("pid", [1, 2]))).not.toBe(controllerFingerprint(result("pid", [1, 2], 1.1)));
    expect(controllerFingerprint(result("pid", [1, 2]))).not.toBe(controllerFingerprint(result("pi2d", [1, 2])));
    expect(hashString("a")).not.toBe(hashString("b"));
  });
});

describe("LruCache", () => {
  it("evicts the least recently used entry", () => {
    const cache = new LruCache<SimulationResult>(2);
    cache.put("a", simulation("a"));
    cache.put("b", simulation("b"));
    cache.get("a");
    cache.put("c", simulation("c"));
    expect(cache.has("a")).toBe(true);
    expect(cache.has("b")).toBe(false);
    expect(cache.has("c")).toBe(true);
    expect(cache.size).toBe(2);
  });
});
