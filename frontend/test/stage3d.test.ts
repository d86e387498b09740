import { describe, expect, it } from "vitest";
import { vizCaption, vizOffText } from "../src/ui/stage3d";
import type { VizState } from "../src/types";

const state = (over: Partial<VizState>): VizState => ({
  status: "running", port: 8776, scenarios: ["step 1 µm (reference)"], controllers: ["pi2d", "cglp_pi2d"],
  scenario: "step 1 µm (reference)", names: ["PI²D", "CgLp-PI²D"], plant: "the stage model", ...over,
});

describe("the 3D view's caption", () => {
  it("names the controllers on each side and whose parameters they have", () => {
    expect(vizCaption(state({ params: { w_r_rad_s: 900 } }), true)).toMatch(
      /^Left: PI²D, right: CgLp-PI²D, with the design on screen \(its parameters\) on the stage model:/);
    expect(vizCaption(state({}), true)).toMatch(/with the paper's default parameters on the stage model/);
    expect(vizCaption(state({ params: { k_p: 3 }, plant: "the design's transfer-function plant" }), false))
      .toMatch(/with an earlier design \(it updates when in view\) on the design's transfer-function plant/);
  });
});

describe("the 3D view's absence", () => {
  it("says how to start it when the server runs without it, and why it could not start otherwise", () => {
    expect(vizOffText({ status: "off" })).toMatch(/started without it: `resetlab serve` starts it unless --no-viser/);
    expect(vizOffText({ status: "failed", error: "the 3D view could not start (OSError: no port)" })).toBe(
      "3D view not running: the 3D view could not start (OSError: no port)");
  });
});
