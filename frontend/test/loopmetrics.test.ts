import { describe, expect, it } from "vitest";
import { frequencyCurvesCsv } from "../src/export";
import {
  anchoredPhaseDeg, defaultFocusHz, estimateMargins, keepFocus, liveMetricTexts, loopMetrics, loopPhaseDeg, nice125,
} from "../src/loopmetrics";
import { magnitudeDb, phaseDeg, sensitivityDb } from "../src/numeric";
import type { AnalyzeResponse, ComplexSeries } from "../src/types";

const logGrid = (fromHz: number, toHz: number, points: number) =>
  Array.from({ length: points }, (_, i) => fromHz * (toHz / fromHz) ** (i / (points - 1)));

/** L(jω) of a rational function (coefficients in descending powers) with a delay, on a grid in Hz. */
function loopOf(freqHz: number[], num: number[], den: number[], delayS = 0): ComplexSeries {
  const re: number[] = [];
  const im: number[] = [];
  const poly = (c: number[], w: number): [number, number] => {
    let a = 0;
    let b = 0;
    for (const coefficient of c) { // Horner in s = jω: (a + jb)·jω + c
      [a, b] = [-b * w + coefficient, a * w];
    }
    return [a, b];
  };
  for (const f of freqHz) {
    const w = 2 * Math.PI * f;
    const [nr, ni] = poly(num, w);
    const [dr, di] = poly(den, w);
    const d = dr * dr + di * di;
    const r = (nr * dr + ni * di) / d;
    const i = (ni * dr - nr * di) / d;
    const c = Math.cos(-w * delayS);
    const s = Math.sin(-w * delayS);
    re.push(r * c - i * s);
    im.push(r * s + i * c);
  }
  return { re, im };
}

describe("loop phase anchored at the first gain crossover", () => {
  // the case: 1e4/(s² + 10 s), 0.5 ms delay, times a double integrator's worth of controller phase
  const freqHz = logGrid(1e-3, 1e4, 320);

  it("lies in (−360°, 0°] at the crossover for a loop whose wrapped phase starts near +90°", () => {
    // 1e4·(s + 30)/s³ ⋅ 1/(s + 10): phase −270° at low frequency, wrapped to +90°
    const loop = loopOf(freqHz, [1e4 * 200, 1e4 * 200 * 30], [1, 10, 0, 0, 0], 0.5e-3);
    const phase = anchoredPhaseDeg(loop);
    const magnitude = magnitudeDb(loop);
    const i = magnitude.findIndex((m, k) => m! >= 0 && magnitude[k + 1]! < 0);
    expect(i).toBeGreaterThan(0);
    expect(phase[i]!).toBeGreaterThan(-360);
    expect(phase[i]!).toBeLessThanOrEqual(0);
    expect(phase[0]!).toBeCloseTo(-270, 0);
  });

  it("uses the server's phase when the answer carries one for every point", () => {
    const loop = { re: [1, 1], im: [0, 0] };
    expect(loopPhaseDeg({ loop, loop_phase_deg: [-400, -410] })).toEqual([-400, -410]);
    expect(loopPhaseDeg({ loop, loop_phase_deg: null })).toEqual([0, 0]);
  });

  it("anchors at the first defined point without a crossover", () => {
    expect(anchoredPhaseDeg({ re: [null, -1, -1], im: [null, 0.001, -0.001] })).toEqual([null,
      expect.closeTo(-180.06, 1), expect.closeTo(-179.94, 1)]);
  });
});

describe("margins estimated from the grid", () => {
  const freqHz = logGrid(1e-3, 1e4, 320);
  // a PID-like loop: 1e4·... on the plant; compared with margins found on a 100× finer grid
  const num = [0.02 * 1e4, 1e4, 1e4 * 20];
  const den = [1, 10, 0, 0];
  const fine = logGrid(1e-3, 1e4, 32000);
  const exact = loopMetrics(fine, { loop: loopOf(fine, num, den, 0.5e-3) });
  const coarse = loopMetrics(freqHz, { loop: loopOf(freqHz, num, den, 0.5e-3) });

  it("finds the crossover, PM, GM and peak |S| within a small error of a fine grid", () => {
    expect(exact.crossoverHz).not.toBeNull();
    expect(coarse.crossoverHz! / exact.crossoverHz!).toBeCloseTo(1, 3);
    expect(coarse.pmDeg!).toBeCloseTo(exact.pmDeg!, 1);
    expect(coarse.gmDb!).toBeCloseTo(exact.gmDb!, 1);
    expect(coarse.peakSDb!).toBeCloseTo(exact.peakSDb!, 1);
    expect(coarse.pmDeg! > 0 && coarse.pmDeg! < 90).toBe(true);
  });

  it("PM is the distance of the crossover phase to −180°", () => {
    expect(coarse.crossoverPhaseDeg! + 180).toBeCloseTo(coarse.pmDeg!, 9);
  });

  it("a pure integrator 100/s has its crossover at 100/(2π) Hz, PM 90°, no phase crossover", () => {
    const loop = loopOf(freqHz, [100], [1, 0]);
    const metrics = estimateMargins(freqHz, magnitudeDb(loop), anchoredPhaseDeg(loop), sensitivityDb(loop));
    expect(metrics.crossoverHz!).toBeCloseTo(100 / (2 * Math.PI), 2);
    expect(metrics.pmDeg!).toBeCloseTo(90, 6);
    expect(metrics.gmDb).toBeNull();
    expect(phaseDeg(loop)[0]!).toBeCloseTo(-90, 6);
  });

  it("no crossover: null margins (a loop below 0 dB everywhere)", () => {
    const loop = loopOf(freqHz, [0.1], [1, 1]);
    const metrics = estimateMargins(freqHz, magnitudeDb(loop), anchoredPhaseDeg(loop), sensitivityDb(loop));
    expect(metrics.crossoverHz).toBeNull();
    expect(metrics.pmDeg).toBeNull();
  });
});

describe("margins strip texts", () => {
  const metrics = { crossoverHz: 150.04, pmDeg: 30.04, crossoverPhaseDeg: -149.96, gmDb: 6.28, gmHz: 600,
    phaseCrossovers: [], peakSDb: 7.91, peakSHz: 300 };

  it("formats each metric with its unit", () => {
    expect(liveMetricTexts(metrics, "hz")).toEqual({ crossover: "150 Hz", pm: "30.0°", gm: "6.3 dB", peak_s: "7.9 dB" });
    expect(liveMetricTexts(metrics, "rad_s").crossover).toBe("943 rad/s");
  });

  it("says none, ∞ or — instead of NaN", () => {
    const none = { ...metrics, crossoverHz: null, pmDeg: null, crossoverPhaseDeg: null, gmDb: null, gmHz: null,
      peakSDb: Number.NaN };
    expect(liveMetricTexts(none, "hz")).toEqual({ crossover: "none", pm: "—", gm: "∞", peak_s: "—" });
    expect(liveMetricTexts(null, "hz")).toEqual({ crossover: "—", pm: "—", gm: "—", peak_s: "—" });
    expect(liveMetricTexts({ ...metrics, pmDeg: -12.34 }, "hz").pm).toBe("-12.3°");
  });
});

describe("the range the frequency plots open on", () => {
  const grid: [number, number] = [1e-3, 1e4];

  it("is 1 Hz – 5 kHz around the stage's 150 Hz crossovers", () => {
    expect(defaultFocusHz([150, 150.2, 149.9], grid)).toEqual([1, 5000]);
  });

  it("spans the lowest to the highest crossover, clamped to the grid", () => {
    expect(defaultFocusHz([2, 3000], grid)).toEqual([0.02, 1e4]);
    expect(defaultFocusHz([0.01], grid)).toEqual([1e-3, 0.5]);
  });

  it("is the whole span without a crossover or for a measured FRF", () => {
    expect(defaultFocusHz([null, null], grid)).toEqual(grid);
    expect(defaultFocusHz([150], [0.1, 1e4], true)).toEqual([0.1, 1e4]);
  });

  it("rounds out to 1-2-5 values", () => {
    expect(nice125(1.5, "down")).toBe(1);
    expect(nice125(4743, "up")).toBe(5000);
    expect(nice125(0.031, "down")).toBeCloseTo(0.02, 12);
    expect(nice125(200, "up")).toBe(200);
  });

  it("keeps the current range while the crossovers stay a decade inside it", () => {
    expect(keepFocus([1, 5000], [2, 5000], [170])).toEqual([1, 5000]);
    expect(keepFocus([1, 5000], [10, 5e4], [1000])).toEqual([10, 5e4]);
    expect(keepFocus(null, [1, 5000], [150])).toEqual([1, 5000]);
  });
});

describe("CSV export", () => {
  const freqHz = logGrid(1e-3, 1e4, 320);
  const zero = { re: freqHz.map(() => 0), im: freqHz.map(() => 0) };
  // a loop whose wrapped phase at crossover reads +90°: 1e4·100·(s + 30)/(s³ (s + 10)), 0.5 ms
  const loop = loopOf(freqHz, [1e6, 3e7], [1, 10, 0, 0, 0], 0.5e-3);
  const df = loopOf(freqHz, [1, 30], [1, 0, 0]);
  const h3 = loopOf(freqHz, [0.1], [1, 100]);
  const analysis = {
    freq_hz: freqHz,
    results: [
      { id: "pi2d", name: "PI²D", gain_scale: 1, df, hosidf: { "3": zero }, loop, harmonic_loops: {},
        loop_phase_deg: null, sensitivity: zero, undefined_points: 0, margins: null },
      { id: "cglp_pi2d", name: "CgLp-PI²D", gain_scale: 1, df, hosidf: { "3": h3 }, loop, harmonic_loops: {},
        loop_phase_deg: null, sensitivity: zero, undefined_points: 0, margins: null },
    ],
  } as unknown as AnalyzeResponse;
  const [header, ...lines] = frequencyCurvesCsv(analysis, ["pi2d", "cglp_pi2d"]).trim().split("\n");
  const names = header.split(",");
  const column = (name: string) => lines.map((line) => {
    const cell = line.split(",")[names.indexOf(name)];
    return cell === "" ? null : Number(cell);
  });

  it("has the loop, |S|, the DF and every harmonic, magnitude and phase, per controller", () => {
    expect(names).toEqual(["freq_hz", "w_rad_s",
      ...["pi2d", "cglp_pi2d"].flatMap((id) => ["loop_mag_db", "loop_phase_deg", "sensitivity_db", "df_mag_db",
        "df_phase_deg", "hosidf3_mag_db", "hosidf3_phase_deg"].map((c) => `${id}_${c}`))]);
    expect(lines).toHaveLength(320);
  });

  it("exports the loop phase anchored at the crossover in (−360°, 0°]", () => {
    const magnitude = column("cglp_pi2d_loop_mag_db");
    const phase = column("cglp_pi2d_loop_phase_deg");
    const i = magnitude.findIndex((m, k) => m! >= 0 && magnitude[k + 1]! < 0);
    expect(i).toBeGreaterThan(0);
    expect(phase[i]!).toBeGreaterThan(-360);
    expect(phase[i]!).toBeLessThanOrEqual(0);
  });

  it("gives the DF's and a harmonic's phase, and none where the harmonic is zero (a linear controller)", () => {
    expect(column("cglp_pi2d_df_phase_deg")[0]!).toBeCloseTo(-180, 0);
    expect(column("cglp_pi2d_hosidf3_phase_deg")[0]!).toBeCloseTo(0, 0);
    expect(column("cglp_pi2d_hosidf3_phase_deg")[319]!).toBeCloseTo(-90, 0);
    expect(column("pi2d_hosidf3_phase_deg").every((v) => v === null)).toBe(true);
    expect(column("pi2d_hosidf3_mag_db").every((v) => v === null)).toBe(true);
  });
});
