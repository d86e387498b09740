import { describe, expect, it } from "vitest";
import { decodeDesign, encodeDesign } from "../src/hash";
import { defaultDesign, specFromPresets, type DesignState } from "../src/state";
import { PRESETS } from "./fixtures";

const spec = specFromPresets(PRESETS);
const defaults = defaultDesign(spec);

function edited(): DesignState {
  return {
    ...defaults,
    params: { ...defaults.params, w_r_rad_s: 2000.5, k_p: 1e-3, gamma: -0.25, normalize: false, w_b_rad_s: 0.1 / 3 },
    visible: { ...defaults.visible, pid: false, c_hpf: false },
    units: "rad_s",
    harmonicN: 7,
    scenario: { ...defaults.scenario, target: "disturbance", sineFreqHz: 20, sineAmplitude: 0.5, noiseBandHz: [1, 40] },
    plant: { kind: "tf", num: [5e4], den: [1, 2 * 0.02 * 83.574, 83.574 ** 2], delayS: 4.848e-4 },
  };
}

describe("URL hash", () => {
  it("round-trips an edited design exactly", () => {
    const design = edited();
    const { design: decoded, problems } = decodeDesign(encodeDesign(design), defaults, spec);
    expect(problems).toEqual([]);
    expect(decoded).toEqual(design);
  });

  it("round-trips the defaults and a measured FRF plant", () => {
    const design: DesignState = {
      ...defaults,
      plant: { kind: "frd", name: "stage chirp", freqHz: [1, 10, 100.5], re: [1, -0.5, 1e-9], im: [0, -0.25, -3] },
    };
    expect(decodeDesign(encodeDesign(defaults), defaults, spec).design).toEqual(defaults);
    expect(decodeDesign(encodeDesign(design), defaults, spec).design).toEqual(design);
  });

  it("gives the defaults for an empty hash", () => {
    expect(decodeDesign("", defaults, spec)).toEqual({ design: defaults, problems: [] });
    expect(decodeDesign("#", defaults, spec)).toEqual({ design: defaults, problems: [] });
  });

  it("keeps the defaults for missing keys", () => {
    const { design } = decodeDesign("#w_r_rad_s=1500", defaults, spec);
    expect(design.params.w_r_rad_s).toBe(1500);
    expect({ ...design, params: { ...design.params, w_r_rad_s: defaults.params.w_r_rad_s } }).toEqual(defaults);
  });

  it("survives garbage: defaults plus problems, never a throw", () => {
    for (const garbage of ["#%%%", "#&&&==", "#k_p=abc&gamma=5&units=furlongs&n=4&plant=rocket",
      "#show=nobody&w_r_rad_s=&sine_hz=-3&noise_band_hz=30,1", "#" + "x".repeat(5000), "#plant=tf&num=1,a"]) {
      const { design, problems } = decodeDesign(garbage, defaults, spec);
      expect(design.params).toEqual(defaults.params);
      expect(design.units).toBe("hz");
      expect(design.harmonicN).toBe(3);
      expect(design.plant).toEqual({ kind: "stage" });
      expect(design.scenario).toEqual(defaults.scenario);
      expect(Array.isArray(problems)).toBe(true);
    }
    expect(decodeDesign("#k_p=abc&gamma=5", defaults, spec).problems.length).toBe(2);
  });

  it("rejects out-of-range parameters and keeps the default", () => {
    const { design, problems } = decodeDesign("#k_p=-1&w_r_rad_s=1e9", defaults, spec);
    expect(design.params.k_p).toBe(3.49);
    expect(design.params.w_r_rad_s).toBe(1317);
    expect(problems).toHaveLength(2);
  });

  it("reads an empty show list as every controller hidden", () => {
    const { design } = decodeDesign("#show=", defaults, spec);
    expect(Object.values(design.visible).every((shown) => !shown)).toBe(true);
  });
});
