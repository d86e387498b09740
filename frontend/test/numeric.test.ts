import { describe, expect, it } from "vitest";
import {
  formatNumber, logSliderPosition, logSliderValue, magnitudeDb, phaseDeg, sensitivityDb, unwrapDeg,
} from "../src/numeric";
import { parseFrfCsv } from "../src/frf";
import { issueTarget, parseErrorBody } from "../src/api";

describe("phase unwrapping", () => {
  it("undoes the wrap of a pure delay e^{-jωτ}", () => {
    const tauS = 0.4848e-3;
    const freqHz = Array.from({ length: 400 }, (_, i) => 10 ** (-2 + (6 * i) / 399));
    const exact = freqHz.map((f) => (-2 * Math.PI * f * tauS * 180) / Math.PI);
    const wrapped = phaseDeg({ re: freqHz.map((f) => Math.cos(2 * Math.PI * f * tauS)),
      im: freqHz.map((f) => -Math.sin(2 * Math.PI * f * tauS)) });
    const unwrapped = unwrapDeg(wrapped) as number[];
    unwrapped.forEach((value, i) => expect(value).toBeCloseTo(exact[i], 9));
  });

  it("keeps gaps and continues across them", () => {
    expect(unwrapDeg([170, -170, null, 170])).toEqual([170, 190, null, 170]);
  });

  it("anchors the first point near a reference", () => {
    expect(unwrapDeg([170, 100], -180)).toEqual([-190, -260]);
  });
});

describe("magnitudes", () => {
  it("are in dB with nulls passed through", () => {
    const db = magnitudeDb({ re: [10, 0, null], im: [0, 0.1, 1] });
    expect(db[0]).toBeCloseTo(20, 12);
    expect(db[1]).toBeCloseTo(-20, 12);
    expect(db[2]).toBeNull();
  });

  it("|S| = 1/|1+L|: L = -2 gives 0 dB, L = 1 gives -6.02 dB", () => {
    const s = sensitivityDb({ re: [-2, 1], im: [0, 0] });
    expect(s[0]).toBeCloseTo(0, 12);
    expect(s[1]).toBeCloseTo(-20 * Math.log10(2), 12);
  });
});

describe("log sliders", () => {
  it("map the ends and round-trip within one step", () => {
    expect(logSliderPosition(1e-2, 1e-2, 1e6, 1000)).toBe(0);
    expect(logSliderPosition(1e6, 1e-2, 1e6, 1000)).toBe(1000);
    expect(logSliderPosition(1e9, 1e-2, 1e6, 1000)).toBe(1000);
    const position = logSliderPosition(1317, 1e-2, 1e6, 1000);
    const value = logSliderValue(position, 1e-2, 1e6, 1000);
    expect(Math.abs(Math.log(value / 1317))).toBeLessThan(Math.log(1e8) / 1000);
  });

  it("format numbers compactly", () => {
    expect(formatNumber(1317)).toBe("1317");
    expect(formatNumber(188.5714)).toBe("188.57");
    expect(formatNumber(0.0628318)).toBe("0.062832");
    expect(formatNumber(null)).toBe("—");
    expect(formatNumber(2.5e-7)).toBe("2.5e-7");
  });
});

describe("FRF CSV", () => {
  it("reads freq_hz, mag_db, phase_deg with a header", () => {
    const frf = parseFrfCsv("freq_hz,mag_db,phase_deg\n10,20,-90\n1,0,0\n");
    expect(frf.freqHz).toEqual([1, 10]);
    expect(frf.re[0]).toBeCloseTo(1, 12);
    expect(frf.re[1]).toBeCloseTo(0, 12);
    expect(frf.im[1]).toBeCloseTo(-10, 12);
  });

  it("reads freq_hz, re, im by header names in any order, and without a header when told", () => {
    expect(parseFrfCsv("im;re;freq_hz\n-1;2;5\n0;1;6").re).toEqual([2, 1]);
    expect(parseFrfCsv("# chirp\n1 2 3\n4 5 6", "re_im")).toEqual({ freqHz: [1, 4], re: [2, 5], im: [3, 6], layout: "re_im" });
  });

  it("says which line is wrong", () => {
    expect(() => parseFrfCsv("freq_hz,mag_db,phase_deg\n1,2,3\n2,x,3")).toThrow(/line 3/);
    expect(() => parseFrfCsv("1,2,3")).toThrow(/at least two/);
    expect(() => parseFrfCsv("a,b,c\n1,2,3")).toThrow(/freq_hz/);
    expect(() => parseFrfCsv("0,2,3\n1,2,3")).toThrow(/positive/);
  });
});

describe("API errors", () => {
  it("map FastAPI locations to the control that caused them", () => {
    expect(issueTarget(["body", "controllers", 7, "params", "w_r_rad_s"])).toEqual({ kind: "param", name: "w_r_rad_s" });
    expect(issueTarget(["body", "plant", "den"])).toEqual({ kind: "plant" });
    expect(issueTarget(["body", "scenario", "freq_hz"])).toEqual({ kind: "scenario", field: "sineFreqHz" });
    expect(issueTarget(["body", "scenario", "duration_s"], "noise")).toEqual({ kind: "scenario", field: "noiseDurationS" });
    expect(issueTarget(["body", "scenario", "band_hz", 1])).toEqual({ kind: "scenario", field: "bandHighHz" });
    expect(issueTarget(["body", "quantization_um"])).toEqual({ kind: "scenario", field: "quantizationUm" });
    expect(issueTarget(["body", "scenario"])).toEqual({ kind: "scenario", field: null });
    expect(issueTarget(["body", "grid"])).toEqual({ kind: "general" });
  });

  it("parse list, string and non-JSON bodies", () => {
    expect(parseErrorBody(422, '{"detail":[{"loc":["body","params","k_p"],"msg":"bad","type":"value_error"}]}'))
      .toEqual([{ loc: ["body", "params", "k_p"], msg: "bad", type: "value_error" }]);
    expect(parseErrorBody(400, '{"detail":"nope"}')).toEqual([{ loc: [], msg: "nope" }]);
    expect(parseErrorBody(500, "Internal Server Error")).toEqual([{ loc: [], msg: "Internal Server Error" }]);
  });
});
