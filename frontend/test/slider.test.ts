import { describe, expect, it } from "vitest";
import {
  dragValue, FINE_FACTOR, inWindow, keyPositions, nudge, positionOf, sliderWindow, valueAt, wheelPositions,
} from "../src/slider";
import { PRESETS } from "./fixtures";

const W_R = PRESETS.params.w_r_rad_s; // 1317 rad/s in [1e-2, 1e6]
const GAMMA = PRESETS.params.gamma; // [-0.99, 0.99]
const W_C = PRESETS.params.w_c_rad_s; // [1, 1e5]

describe("slider span", () => {
  it("is two decades centred on a frequency's value, 100 positions per decade", () => {
    const span = sliderWindow(W_R, 1317);
    expect(span.log).toBe(true);
    expect(span.low).toBeCloseTo(131.7, 9);
    expect(span.high).toBeCloseTo(13170, 9);
    expect(span.steps).toBe(200);
    expect(positionOf(span, 1317)).toBeCloseTo(100, 9);
    expect(valueAt(span, 150)).toBeCloseTo(1317 * Math.sqrt(10), 6);
  });

  it("stays inside the parameter's bounds, keeping two decades where it can", () => {
    const nearTop = sliderWindow(W_C, 5e4);
    expect(nearTop.high).toBe(1e5);
    expect(nearTop.low).toBeCloseTo(1e3, 9);
    const nearBottom = sliderWindow(W_C, 2);
    expect(nearBottom.low).toBe(1);
    expect(nearBottom.high).toBeCloseTo(100, 9);
    expect(nearBottom.steps).toBe(200);
  });

  it("spans a bounded ratio's whole range linearly", () => {
    const span = sliderWindow(GAMMA, 0.3);
    expect(span).toEqual({ log: false, low: -0.99, high: 0.99, steps: 198 });
    expect(valueAt(span, 99)).toBeCloseTo(0, 12);
  });

  it("a 45 px drag on a 160 px track moves far less than a decade", () => {
    const span = sliderWindow(W_R, 1317);
    const positions = (45 / 160) * span.steps;
    const moved = dragValue(W_R, span, { position: 100, value: 1317 }, 100 + positions, false);
    expect(moved / 1317).toBeGreaterThan(3);
    expect(moved / 1317).toBeLessThan(4); // 10^(56/100) = 3.65; the full-range slider gave ×280
  });

  it("with Shift, a drag moves ten times slower from where Shift was pressed", () => {
    const span = sliderWindow(W_R, 1317);
    const fine = dragValue(W_R, span, { position: 120, value: 2000 }, 130, true);
    expect(fine).toBeCloseTo(Number((2000 * Math.pow(10, 10 / 100 / FINE_FACTOR)).toPrecision(6)), 6);
    expect(dragValue(W_R, span, { position: 120, value: 2000 }, 130, false)).toBeCloseTo(2000 * Math.pow(10, 0.1), 0);
  });

  it("tells when a value leaves the span", () => {
    const span = sliderWindow(W_R, 1317);
    expect(inWindow(span, 13170)).toBe(true);
    expect(inWindow(span, 13200)).toBe(false);
    expect(inWindow(span, 100)).toBe(false);
  });
});

describe("slider steps", () => {
  it("keys: arrows one position, PageUp/PageDown ten, Shift a tenth", () => {
    expect(keyPositions("ArrowRight", false)).toBe(1);
    expect(keyPositions("ArrowDown", false)).toBe(-1);
    expect(keyPositions("ArrowLeft", true)).toBeCloseTo(-0.1, 12);
    expect(keyPositions("PageUp", false)).toBe(10);
    expect(keyPositions("Home", false)).toBeNull();
  });

  it("wheel: a notch up two positions, Shift a fifth of a position; a horizontal wheel counts", () => {
    expect(wheelPositions(-100, 0, false)).toBe(2);
    expect(wheelPositions(100, 0, false)).toBe(-2);
    expect(wheelPositions(0, -50, true)).toBeCloseTo(0.2, 12);
    expect(wheelPositions(0, 0, false)).toBe(0);
  });

  it("a step moves by a fixed ratio on a log span, a fixed amount on a linear one, within the bounds", () => {
    const span = sliderWindow(W_R, 1317);
    expect(nudge(W_R, span, 1317, 1)).toBe(Number((1317 * Math.pow(10, 0.01)).toPrecision(6)));
    expect(nudge(W_R, span, 1317, 0.1)).toBe(Number((1317 * Math.pow(10, 0.001)).toPrecision(6)));
    expect(nudge(W_R, sliderWindow(W_R, 9.9e5), 9.9e5, 10)).toBe(1e6);
    const gamma = sliderWindow(GAMMA, 0);
    expect(nudge(GAMMA, gamma, 0, 1)).toBeCloseTo(0.01, 12);
    expect(nudge(GAMMA, gamma, 0.985, 1)).toBe(0.99);
  });
});
