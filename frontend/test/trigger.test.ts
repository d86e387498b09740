import { describe, expect, it } from "vitest";
import { triggerChanges } from "../src/dependency";
import { decodeDesign, encodeDesign } from "../src/hash";
import {
  analyzeRequest, closedLoopCheckRequest, controllerRequests, designKey, designTriggerRequest, exportRequest,
  measurementRequest,
} from "../src/session/requests";
import { defaultDesign, sanitizeDesign, specFromPresets, type DesignState } from "../src/state";
import {
  DEFAULT_TRIGGER, describeTrigger, LEAD_RATIO, resetControllerIds, resetControllers, sanitizeTrigger, triggerFor,
  triggerResponse, triggerTf, type TriggerState,
} from "../src/trigger";
import { PRESETS } from "./fixtures";

const spec = specFromPresets(PRESETS);
const defaults = defaultDesign(spec);
const withTrigger = (trigger: Partial<TriggerState>): DesignState =>
  ({ ...defaults, trigger: { ...DEFAULT_TRIGGER, exclude: [], ...trigger } });

describe("the trigger filter C_s", () => {
  it("is a unity-DC-gain lead or lag with its corner where asked", () => {
    const w = 2 * Math.PI * 12.5;
    expect(triggerTf("lead", 12.5)).toEqual({ num: [LEAD_RATIO, LEAD_RATIO * w], den: [1, LEAD_RATIO * w] });
    expect(triggerTf("lag", 12.5)).toEqual({ num: [w], den: [1, w] });
    expect(triggerTf("none", 12.5)).toBeNull();
    const lag = triggerResponse(triggerTf("lag", 12.5)!, 12.5);
    expect(lag.phaseDeg).toBeCloseTo(-45, 12);
    expect(lag.magnitude).toBeCloseTo(Math.SQRT1_2, 14);
    // the lead's largest phase asin((N - 1)/(N + 1)) = 54.90° at √N times the corner; unity gain at DC
    const lead = triggerTf("lead", 12.5)!;
    expect(triggerResponse(lead, 12.5 * Math.sqrt(LEAD_RATIO)).phaseDeg).toBeCloseTo((Math.asin(9 / 11) * 180) / Math.PI, 10);
    expect(triggerResponse(lead, 1e-9).magnitude).toBeCloseTo(1, 12);
    expect(triggerResponse(lead, 1e9).magnitude).toBeCloseTo(LEAD_RATIO, 6);
  });

  it("applies to the reset controllers that are not opted out", () => {
    const reset = resetControllers();
    const trigger = { ...DEFAULT_TRIGGER, kind: "lag" as const, exclude: ["c_lpf"] };
    expect(triggerFor(trigger, "picid", reset)).toEqual(triggerTf("lag", 10));
    expect(triggerFor(trigger, "c_lpf", reset)).toBeNull();
    expect(triggerFor(trigger, "pid", reset)).toBeNull();
    expect(triggerFor(trigger, "pi2d", reset)).toBeNull();
    expect(describeTrigger({ ...trigger, minResetIntervalS: 0.002 })).toBe("lag C_s, corner 10 Hz, ≥ 2 ms between resets (every reset controller)");
    expect(describeTrigger(DEFAULT_TRIGGER)).toBe("reset at e = 0");
  });

  it("finds the reset controllers in the presets' block trees", () => {
    const leaf = (reset: number | null) => ({ tf: { num: [1], den: [1, 0] }, reset, label: "" });
    expect(resetControllerIds([
      { id: "lin", structure: { series: [leaf(null), leaf(null)], reset: null } },
      { id: "deep", structure: { series: [{ parallel: [leaf(null), leaf(0)], reset: null }], reset: null } },
      { id: "partial", structure: { series: [leaf(-0.3)], reset: null } },
    ])).toEqual(["deep", "partial"]);
  });
});

describe("the trigger in the design", () => {
  it("round-trips through the URL hash, and the defaults write no trigger keys", () => {
    const design = withTrigger({ kind: "lead", cornerHz: 37.25, minResetIntervalS: 0.0015, exclude: ["picid", "c_hpf"] });
    const hash = encodeDesign(design);
    expect(hash).toContain("trig=lead&trig_hz=37.25&trig_gap_s=0.0015&trig_off=picid,c_hpf");
    const { design: decoded, problems } = decodeDesign(hash, defaults, spec);
    expect(problems).toEqual([]);
    expect(decoded).toEqual(design);
    expect(encodeDesign(defaults)).not.toContain("trig");
    expect(decodeDesign(encodeDesign(defaults), defaults, spec).design.trigger).toEqual(DEFAULT_TRIGGER);
  });

  it("ignores invalid trigger values with a notice, keeping the rest", () => {
    const { design, problems } = decodeDesign("#trig=notch&trig_hz=-3&trig_gap_s=2&trig_off=picid,nope", defaults, spec);
    expect(design.trigger).toEqual({ ...DEFAULT_TRIGGER, exclude: ["picid"] });
    expect(problems).toEqual([
      "trigger kind must be none, lead or lag",
      "trigger corner must be within 0.01 Hz to 10000 Hz",
      "min reset interval must be within 0 s to 1 s",
      "trigger opt-out: unknown controller nope",
    ]);
    const problems2: string[] = [];
    expect(sanitizeTrigger("lead", DEFAULT_TRIGGER, spec.controllerIds, problems2)).toEqual(DEFAULT_TRIGGER);
    expect(problems2).toEqual(["trigger is not an object"]);
    // a design file without a trigger keeps the base one
    expect(sanitizeDesign({ units: "hz" }, withTrigger({ kind: "lag" }), spec).design.trigger.kind).toBe("lag");
  });

  it("the request bodies carry reset_trigger and min_reset_interval_s, and only when set", () => {
    const design = withTrigger({ kind: "lead", cornerHz: 50, minResetIntervalS: 0.002, exclude: ["c_hpf"] });
    const w = 2 * Math.PI * 50;
    const bodies = controllerRequests(spec.controllerIds, design);
    const byId = Object.fromEntries(bodies.map((c) => [c.preset, c]));
    expect(byId.picid.reset_trigger).toEqual({ num: [10, 10 * w], den: [1, 10 * w] });
    expect(byId.pid.reset_trigger).toBeUndefined();
    expect(byId.c_hpf.reset_trigger).toBeUndefined();
    expect(analyzeRequest(spec.controllerIds, design).controllers).toEqual(bodies);
    expect(measurementRequest(design).min_reset_interval_s).toBe(0.002);
    expect(closedLoopCheckRequest(design, bodies, [10], "reference").min_reset_interval_s).toBe(0.002);
    const exported = exportRequest(design, "picid", 10_000, "ctl");
    expect(exported.controller.reset_trigger).toEqual(byId.picid.reset_trigger);
    expect(exported.min_reset_interval_s).toBe(0.002);
    // without a trigger the bodies are exactly what they were
    expect(JSON.stringify(controllerRequests(spec.controllerIds, defaults))).not.toContain("reset_trigger");
    expect("min_reset_interval_s" in measurementRequest(defaults)).toBe(false);
    expect(designKey(defaults)).toBe(JSON.stringify([{ kind: "stage" }, defaults.params]));
    expect(designKey(design)).not.toBe(designKey(defaults));
    const propose = designTriggerRequest(design, "picid", [5, 20], "auto");
    expect(propose).toMatchObject({ controller: { preset: "picid" }, band_hz: [5, 20], kind: "auto",
      min_reset_interval_s: 0.002 });
    expect(propose.controller.reset_trigger).toBeUndefined(); // the helper searches its own
  });

  it("a change of the trigger alone asks only for the controllers whose trigger changed", () => {
    const before = analyzeRequest(spec.controllerIds, withTrigger({ kind: "lag", cornerHz: 10 }));
    const after = analyzeRequest(spec.controllerIds, withTrigger({ kind: "lag", cornerHz: 12 }));
    expect(triggerChanges(before, after)).toEqual(["picid", "c_iblpf", "c_ibhpf", "c_lpf", "c_hpf", "cglp_pi2d"]);
    const optOut = analyzeRequest(spec.controllerIds, withTrigger({ kind: "lag", cornerHz: 10, exclude: ["c_lpf"] }));
    expect(triggerChanges(before, optOut)).toEqual(["c_lpf"]);
    expect(triggerChanges(before, before)).toBeNull();
    const otherParam = analyzeRequest(spec.controllerIds,
      { ...withTrigger({ kind: "lag", cornerHz: 12 }), params: { ...defaults.params, k_p: 2 } });
    expect(triggerChanges(before, otherParam)).toBeNull(); // a parameter changed too: not the trigger alone
  });
});
