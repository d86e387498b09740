import { describe, expect, it } from "vitest";
import type uPlot from "uplot";
import { DIMMED_ALPHA, FrequencyFocus } from "../src/ui/focus";

/** The parts of a uPlot instance the focus reads: its x data and x scale. */
const fakePlot = (x: number[]) => ({ data: [x], scales: { x: { min: x[0], max: x[x.length - 1] } } }) as unknown as uPlot;

describe("the frequency plots' shared view", () => {
  const x = [1e-3, 1e-2, 0.1, 1, 10, 100, 1e3, 1e4];

  it("answers uPlot's own rescaling with the default range and keeps an explicit one", () => {
    const focus = new FrequencyFocus();
    const u = fakePlot(x);
    expect(focus.xRange(u, 1e-3, 1e4)).toEqual([1e-3, 1e4]); // no default yet
    focus.setDefault([1, 5000]);
    expect(focus.xRange(u, 1e-3, 1e4)).toEqual([1, 5000]);
    expect(focus.xRange(u, 2, 300)).toEqual([2, 300]); // a box zoom
  });

  it("takes an x range other than its own as the user's zoom, kept through redraws until reset", () => {
    const focus = new FrequencyFocus();
    focus.setDefault([1, 5000]);
    const u = fakePlot(x);
    (u.scales.x as { min: number; max: number }) = { min: 1, max: 5000 };
    focus.scaleChanged(u, "x");
    expect(focus.zoomed).toBe(false); // its own range
    (u.scales.x as { min: number; max: number }) = { min: 20, max: 400 };
    focus.scaleChanged(u, "x");
    expect(focus.zoomed).toBe(true);
    expect(focus.rangeHz()).toEqual([20, 400]);
    expect(focus.xRange(u, 1e-3, 1e4)).toEqual([20, 400]); // setData keeps the zoom
    focus.setDefault([2, 5000]);
    expect(focus.rangeHz()).toEqual([20, 400]); // a new default does not undo a zoom
    focus.resetZoom();
    expect(focus.zoomed).toBe(false);
    expect(focus.xRange(u, 1e-3, 1e4)).toEqual([2, 5000]);
  });

  it("converts its range (Hz) to the display units and clamps it to the data", () => {
    const focus = new FrequencyFocus();
    focus.setDefault([1, 5000]);
    focus.units = "rad_s";
    const w = x.map((f) => 2 * Math.PI * f);
    const [low, high] = focus.xRange(fakePlot(w), w[0], w[w.length - 1]);
    expect(low).toBeCloseTo(2 * Math.PI, 9);
    expect(high).toBeCloseTo(2 * Math.PI * 5000, 6);
    focus.units = "hz";
    focus.setDefault([1e-4, 1e5]);
    expect(focus.xRange(fakePlot(x), 1e-3, 1e4)).toEqual([1e-3, 1e4]);
  });

  it("solo dims every other controller; again un-solos", () => {
    const focus = new FrequencyFocus();
    focus.toggleSolo("cglp_pi2d");
    expect(focus.solo).toBe("cglp_pi2d");
    expect(focus.alphaOf("cglp_pi2d")).toBe(1);
    expect(focus.alphaOf("pid")).toBe(DIMMED_ALPHA);
    focus.toggleSolo("cglp_pi2d");
    expect(focus.solo).toBeNull();
    expect(focus.alphaOf("pid")).toBe(1);
  });
});
