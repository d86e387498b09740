import { describe, expect, it } from "vitest";
import { decodeDesign, encodeDesign } from "../src/hash";
import { measurementRequest, scenarioRequest, simulateRequest, analyzeRequest } from "../src/session/requests";
import { defaultDesign, PAPER_ENCODER_UM, sanitizeDesign, specFromPresets, type DesignState } from "../src/state";
import { measurementCaption, steadyRange } from "../src/timeview";
import { PRESETS } from "./fixtures";

const spec = specFromPresets(PRESETS);
const defaults = defaultDesign(spec);
const withScenario = (patch: Partial<DesignState["scenario"]>): DesignState =>
  ({ ...defaults, scenario: { ...defaults.scenario, ...patch } });

describe("measurement chain of the time plots", () => {
  it("is the paper's setup by default: its 100 nm encoder on, no added noise", () => {
    expect(PAPER_ENCODER_UM).toBe(0.1);
    expect(defaults.scenario.quantizationUm).toBe(0.1);
    expect(measurementRequest(defaults)).toEqual({ quantization_um: 0.1, noise_rms_um: 0, noise_seed: 1 });
    expect(measurementCaption(defaults.scenario)).toBe("encoder 100 nm, noise off");
    const ideal = withScenario({ quantization: false });
    expect(measurementRequest(ideal)).toEqual({ quantization_um: 0, noise_rms_um: 0, noise_seed: 1 });
    expect(measurementCaption(ideal.scenario)).toBe("encoder quantisation off, noise off");
  });

  it("switched on, goes into the simulate request and the caption", () => {
    const design = withScenario({ quantization: true, measurementNoise: true, measurementNoiseUm: 0.02 });
    const analyzed = analyzeRequest(["pid"], design);
    const body = simulateRequest(analyzed, analyzed.controllers, "sine", scenarioRequest("sine", design, false), false,
      measurementRequest(design));
    expect(body.quantization_um).toBe(0.1);
    expect(body.noise_rms_um).toBe(0.02);
    expect(measurementCaption(design.scenario)).toBe("encoder 100 nm, noise 20 nm RMS");
  });

  it("and the sine plot's y-range choice round-trip through the URL hash", () => {
    const design = withScenario({ quantization: true, quantizationUm: 0.005, measurementNoise: true,
      measurementNoiseUm: 0.003, sineYRange: "full" });
    const { design: decoded, problems } = decodeDesign(encodeDesign(design), defaults, spec);
    expect(problems).toEqual([]);
    expect(decoded.scenario).toEqual(design.scenario);
    const old = decodeDesign("#v=1&sine_hz=20", defaults, spec).design; // a link from before the switches
    expect(old.scenario.quantization).toBe(true); // the defaults
    expect(old.scenario.sineYRange).toBe("steady");
  });

  it("refuses a bad switch or resolution from a file with the field named", () => {
    const { problems } = sanitizeDesign({ scenario: { quantization: "yes", quantizationUm: -1, sineYRange: "x" } },
      defaults, spec);
    expect(problems).toEqual(["scenario.quantizationUm must be a positive number",
      "scenario.quantization must be true or false", "scenario.sineYRange must be steady or full"]);
  });
});

describe("steady-state y-range of the sine plot", () => {
  it("comes from the last periods, not the start-up transient", () => {
    const fs = 1000;
    const t = Array.from({ length: 2001 }, (_, i) => i / fs); // 2 s of a 10 Hz sine
    const e = t.map((ts) => 5 * Math.exp(-ts / 0.05) + 0.2 * Math.sin(2 * Math.PI * 10 * ts));
    const range = steadyRange(t, [e], 10)!;
    expect(range[0]).toBeCloseTo(-0.24, 3);
    expect(range[1]).toBeCloseTo(0.24, 3);
    expect(Math.max(...e)).toBeGreaterThan(4); // the transient the whole-run range would show
  });

  it("skips nulls (curves joined on other sample times) and has no range without values", () => {
    const t = [0, 0.1, 0.2, 0.3, 0.4];
    expect(steadyRange(t, [[9, null, 1, null, -1]], 1)).toEqual([-1.2, 1.2]);
    expect(steadyRange(t, [[1, null, null, null, null]], 1)).toBeNull();
  });
});
