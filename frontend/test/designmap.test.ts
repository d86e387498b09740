import { describe, expect, it } from "vitest";
import {
  asRows, axisProblem, axisValues, cellCoordinate, cellToPixel, colourOf, colourRange, contourSegments, defaultAxis,
  hitTest, MISSING_RGB,
} from "../src/designmap";
import { sweepRequest } from "../src/session/requests";
import { defaultDesign } from "../src/state";

describe("axes", () => {
  it("spaces values as numpy's linspace and logspace", () => {
    expect(axisValues({ name: "gamma", min: -0.5, max: 0.5, points: 5, scale: "linear" })).toEqual(
      [-0.5, -0.25, 0, 0.25, 0.5]);
    const log = axisValues({ name: "w_r_rad_s", min: 300, max: 3000, points: 3, scale: "log" });
    expect(log[0]).toBeCloseTo(300, 10);
    expect(log[1]).toBeCloseTo(948.6832980505138, 9);
    expect(log[2]).toBeCloseTo(3000, 9);
    expect(axisValues({ name: "gamma", min: 0.2, max: 0.2, points: 1, scale: "linear" })).toEqual([0.2]);
  });

  it("refuses ranges the server would, in the UI's words", () => {
    const ok = { name: "gamma", min: -0.5, max: 0.5, points: 21, scale: "linear" as const };
    expect(axisProblem(ok, [-0.99, 0.99], "γ")).toBeNull();
    expect(axisProblem({ ...ok, points: 101 }, [-0.99, 0.99], "γ")).toBe("γ: points must be a whole number from 1 to 100");
    expect(axisProblem({ ...ok, points: 2.5 }, [-0.99, 0.99], "γ")).toMatch(/whole number/);
    expect(axisProblem({ ...ok, min: 0.5, max: 0.1 }, [-0.99, 0.99], "γ")).toBe("γ: the range's start must be below its end");
    expect(axisProblem({ ...ok, scale: "log" }, [-0.99, 0.99], "γ")).toBe("γ: a log range needs positive ends");
    expect(axisProblem({ ...ok, max: 1.5 }, [-0.99, 0.99], "γ")).toBe("γ: the range must lie within [-0.99, 0.99]");
    expect(axisProblem({ ...ok, min: Number.NaN }, [-0.99, 0.99], "γ")).toBe("γ: the range needs numbers");
  });

  it("defaults to γ over [-0.5, 0.5] and a decade around a frequency, within its bounds", () => {
    expect(defaultAxis("gamma", 0.3, [-0.99, 0.99])).toEqual({ name: "gamma", min: -0.5, max: 0.5, points: 21,
      scale: "linear" });
    expect(defaultAxis("w_r_rad_s", 1317, [0.01, 1e6], 25)).toEqual({ name: "w_r_rad_s", min: 416, max: 4160,
      points: 25, scale: "log" });
    expect(defaultAxis("w_r_rad_s", 0.02, [0.01, 1e6]).min).toBe(0.01);
  });
});

describe("colour scale", () => {
  it("spans the finite values and greys the missing ones", () => {
    const rows = [[1, null, 3], [Number.NaN, 2, 5]];
    expect(colourRange(rows)).toEqual({ min: 1, max: 5 });
    expect(colourRange([[null]])).toBeNull();
    expect(colourRange([[4, 4]])).toEqual({ min: 3.5, max: 4.5 });
    const range = { min: 0, max: 1 };
    expect(colourOf(0, range)).toEqual([68, 1, 84]);
    expect(colourOf(1, range)).toEqual([253, 231, 37]);
    expect(colourOf(2, range)).toEqual([253, 231, 37]); // clamped
    expect(colourOf(0.5, range)).toEqual([33, 145, 140]);
    expect(colourOf(null, range)).toEqual(MISSING_RGB);
  });

  it("reads one axis as one row", () => {
    expect(asRows([1, 2, 3], 1)).toEqual([[1, 2, 3]]);
    expect(asRows([[1], [2]], 2)).toEqual([[1], [2]]);
  });
});

describe("contour at the PM floor", () => {
  it("interpolates a straight level line across a linear ramp", () => {
    // values = 10 × column: the 25° level lies at x = 2.5 in every row
    const rows = [0, 1, 2].map(() => [0, 10, 20, 30, 40]);
    const segments = contourSegments(rows, 25);
    expect(segments).toHaveLength(2);
    for (const s of segments) {
      expect(s.x0).toBeCloseTo(2.5, 12);
      expect(s.x1).toBeCloseTo(2.5, 12);
    }
    expect(segments.map((s) => [s.y0, s.y1].sort())).toEqual([[0, 1], [1, 2]]);
  });

  it("closes around a peak and skips squares with a missing corner", () => {
    const peak = [[0, 0, 0], [0, 10, 0], [0, 0, 0]];
    const segments = contourSegments(peak, 5);
    expect(segments).toHaveLength(4);
    const xs = segments.flatMap((s) => [s.x0, s.x1]);
    expect(Math.min(...xs)).toBeCloseTo(0.5, 12);
    expect(Math.max(...xs)).toBeCloseTo(1.5, 12);
    expect(contourSegments([[0, 10], [null, 10]], 5)).toEqual([]);
  });

  it("draws a crossing along one row across the strip", () => {
    expect(contourSegments([[30, 20, 10]], 25)).toEqual([{ x0: 0.5, y0: -0.5, x1: 0.5, y1: 0.5 }]);
  });
});

describe("hit test and positions", () => {
  const box = { left: 70, top: 12, width: 500, height: 300 };

  it("maps pixels to cells with row 0 at the bottom", () => {
    expect(hitTest(71, 311, box, 3, 5)).toEqual({ row: 0, col: 0 });
    expect(hitTest(569, 13, box, 3, 5)).toEqual({ row: 2, col: 4 });
    expect(hitTest(69, 100, box, 3, 5)).toBeNull();
    expect(hitTest(100, 313, box, 3, 5)).toBeNull();
    const centre = cellToPixel(3, 1, box, 3, 5);
    expect(centre).toEqual({ px: 70 + 3.5 * 100, py: 12 + 300 - 1.5 * 100 });
    expect(hitTest(centre.px, centre.py, box, 3, 5)).toEqual({ row: 1, col: 3 });
  });

  it("places the current design between cells, in log10 on a log axis", () => {
    const values = axisValues({ name: "w_r_rad_s", min: 100, max: 10_000, points: 3, scale: "log" });
    expect(cellCoordinate(1000, values, "log")).toBeCloseTo(1, 12);
    expect(cellCoordinate(3162.2776601683795, values, "log")).toBeCloseTo(1.5, 12);
    expect(cellCoordinate(1e5, values, "log")).toBeNull();
    expect(cellCoordinate(0.25, [0, 0.5, 1], "linear")).toBeCloseTo(0.5, 12);
    expect(cellCoordinate(-0.3, [0, 0.5, 1], "linear")).toBeNull();
  });
});

describe("the sweep request", () => {
  it("sends the design's parameters and plant, and the scenario's sine only for rms and max", () => {
    const spec = { params: { gamma: { value: 0, unit: "", min: -0.99, max: 0.99, label: "γ" } }, controllerIds: ["pid"] };
    const design = defaultDesign(spec as never);
    const grid = { gamma: { min: -0.5, max: 0.5, points: 3, scale: "linear" as const } };
    const frequency = sweepRequest(design, "cglp_pi2d", grid, ["pm_deg"], 2);
    expect(frequency.controller).toEqual({ preset: "cglp_pi2d", params: design.params });
    expect(frequency.scenario).toBeNull();
    expect(frequency.grid).toEqual(grid);
    const timed = sweepRequest(design, "cglp_pi2d", grid, ["rms", "pm_deg"], 2);
    expect(timed.scenario).toEqual({ kind: "sine", target: design.scenario.target, freq_hz: design.scenario.sineFreqHz,
      amplitude: design.scenario.sineAmplitude, duration_s: 2 });
    expect(timed.cl_freq_hz).toBe(design.scenario.sineFreqHz);
  });
});
