import { describe, expect, it } from "vitest";
import { DesignStore, type Change } from "../src/store";
import { defaultDesign, designFromFile, designToFile, sanitizeDesign, specFromPresets } from "../src/state";
import { PRESETS } from "./fixtures";

const spec = specFromPresets(PRESETS);

describe("defaults", () => {
  it("come from the presets: every parameter, every controller visible, Hz, n = 3, stage plant", () => {
    const design = defaultDesign(spec);
    expect(design.params.w_r_rad_s).toBe(1317);
    expect(design.params.normalize).toBe(true);
    expect(Object.keys(design.params)).toHaveLength(12);
    expect(Object.values(design.visible)).toEqual(new Array(8).fill(true));
    expect(design.units).toBe("hz");
    expect(design.harmonicN).toBe(3);
    expect(design.plant).toEqual({ kind: "stage" });
  });
});

describe("DesignStore", () => {
  it("notifies with increasing revisions and the parts that changed", () => {
    const store = new DesignStore(defaultDesign(spec));
    const changes: Change[] = [];
    store.subscribe((_design, change) => changes.push(change));
    store.setParam("w_r_rad_s", 1500, { live: true });
    store.setVisible("pid", false);
    store.update({ units: "rad_s" });
    expect(changes.map((c) => c.revision)).toEqual([1, 2, 3]);
    expect(changes.map((c) => [...c.parts])).toEqual([["params"], ["visible"], ["units"]]);
    expect(changes.map((c) => c.live)).toEqual([true, false, false]);
    expect(store.state.params.w_r_rad_s).toBe(1500);
    expect(store.state.visible.pid).toBe(false);
  });

  it("does not mutate earlier states", () => {
    const store = new DesignStore(defaultDesign(spec));
    const before = store.state;
    store.setParam("k_p", 2);
    expect(before.params.k_p).toBe(3.49);
    expect(store.state.params.k_p).toBe(2);
  });

  it("drops live no-op updates but announces a commit (end of drag)", () => {
    const store = new DesignStore(defaultDesign(spec));
    const changes: Change[] = [];
    store.subscribe((_design, change) => changes.push(change));
    store.setParam("w_r_rad_s", 1500, { live: true });
    store.setParam("w_r_rad_s", 1500, { live: true });
    store.setParam("w_r_rad_s", 1317, { live: true }); // back where the drag began
    expect(changes).toHaveLength(2);
    store.commit();
    expect(changes).toHaveLength(3);
    expect(changes[2].live).toBe(false);
    expect(changes[2].parts.size).toBe(0);
    expect(store.state.params.w_r_rad_s).toBe(1317);
  });

  it("announces the end of a drag once, and nothing without a drag", () => {
    const store = new DesignStore(defaultDesign(spec));
    const changes: Change[] = [];
    store.subscribe((_design, change) => changes.push(change));
    store.commit(); // a press and release without a move
    store.setParam("w_r_rad_s", 1317, { live: true }); // a move that does not change the value
    store.commit();
    expect(changes).toHaveLength(0);
    store.setParam("w_r_rad_s", 1400, { live: true });
    store.commit(); // the slider's `change` event …
    store.commit(); // … and the pointer's release
    expect(changes.map((c) => c.live)).toEqual([true, false]);
    store.setParam("k_p", 2);
    store.commit(); // a committed change is no drag
    expect(changes).toHaveLength(3);
  });

  it("unsubscribes", () => {
    const store = new DesignStore(defaultDesign(spec));
    let calls = 0;
    const unsubscribe = store.subscribe(() => (calls += 1));
    store.setParam("k_p", 2);
    unsubscribe();
    store.setParam("k_p", 3);
    expect(calls).toBe(1);
  });
});

describe("design files", () => {
  it("round-trip through JSON", () => {
    const base = defaultDesign(spec);
    const design = { ...base, params: { ...base.params, gamma: 0.5 }, harmonicN: 9 as const };
    expect(designFromFile(designToFile(design), base, spec)).toEqual({ design, problems: [] });
  });

  it("reject other formats and broken JSON without changing the design", () => {
    const base = defaultDesign(spec);
    expect(designFromFile("{", base, spec).design).toBe(base);
    expect(designFromFile('{"format":"other"}', base, spec).problems).toHaveLength(1);
  });

  it("sanitize unknown parameters and controllers away", () => {
    const base = defaultDesign(spec);
    const { design, problems } = sanitizeDesign({ params: { w_zz: 3 }, visible: { ghost: true, pid: false } }, base, spec);
    expect(design.params).toEqual(base.params);
    expect(design.visible.pid).toBe(false);
    expect("ghost" in design.visible).toBe(false);
    expect(problems).toEqual(["unknown parameter w_zz"]);
  });

  it("tells grab listeners which parameter was grabbed, without a change or a new revision", () => {
    const store = new DesignStore(defaultDesign(spec));
    const grabbed: string[] = [];
    const changes: number[] = [];
    store.subscribe((_design, change) => changes.push(change.revision));
    const stop = store.onGrab((param) => grabbed.push(param));
    store.grab("w_r_rad_s");
    stop();
    store.grab("w_i_rad_s");
    expect(grabbed).toEqual(["w_r_rad_s"]);
    expect(changes).toEqual([]);
    expect(store.revision).toBe(0);
  });
});
