import { describe, expect, it } from "vitest";
import { decodeDesign, encodeDesign } from "../src/hash";
import { defaultDesign, specFromPresets, type DesignState } from "../src/state";
import { HashSync, isTextEntry, undoKey, type HistoryLike } from "../src/ui/hashsync";
import { PRESETS } from "./fixtures";

const spec = specFromPresets(PRESETS);
const defaults = defaultDesign(spec);
const withWr = (wRadS: number): DesignState => ({ ...defaults, params: { ...defaults.params, w_r_rad_s: wRadS } });

/** A tab's history: entries of (state, hash), the current one at `at`. */
class FakeHistory implements HistoryLike {
  entries: { state: unknown; hash: string }[] = [{ state: null, hash: "" }];
  at = 0;
  calls: string[] = [];
  get state() {
    return this.entries[this.at].state;
  }
  get hash() {
    return this.entries[this.at].hash;
  }
  pushState(state: unknown, _: string, url: string) {
    this.calls.push("push");
    this.entries = [...this.entries.slice(0, this.at + 1), { state, hash: url }];
    this.at += 1;
  }
  replaceState(state: unknown, _: string, url: string) {
    this.calls.push("replace");
    this.entries[this.at] = { state, hash: url || this.hash };
  }
  back() {
    if (this.at > 0) this.at -= 1;
  }
  forward() {
    if (this.at < this.entries.length - 1) this.at += 1;
  }
}

function setup() {
  const history = new FakeHistory();
  const sync = new HashSync(defaults, spec, history, history);
  let shown = defaults;
  const apply = ({ design }: { design: DesignState }) => {
    shown = design;
    sync.write(design); // what the app does: the store's change writes the hash
  };
  return { history, sync, apply, shown: () => shown };
}

describe("history of committed designs", () => {
  it("replaces the page's entry on the first write, pushes one per committed change after", () => {
    const { history, sync } = setup();
    sync.write(defaults);
    sync.write(withWr(2000));
    sync.write(withWr(2000)); // the same design again (a release without a move): no entry
    sync.write(withWr(3000));
    expect(history.calls).toEqual(["replace", "push", "push"]);
    expect(history.entries.map((entry) => entry.hash)).toEqual(
      [encodeDesign(defaults), encodeDesign(withWr(2000)), encodeDesign(withWr(3000))]);
    expect(sync.canUndo).toBe(true);
  });

  it("Back and Forward restore the designs, without pushing entries of their own", () => {
    const { history, sync, apply, shown } = setup();
    sync.write(defaults);
    sync.write(withWr(2000));
    sync.write(withWr(3000));
    sync.undo();
    sync.restore(apply);
    expect(shown().params.w_r_rad_s).toBe(2000);
    sync.undo();
    sync.restore(apply);
    expect(shown().params.w_r_rad_s).toBe(1317);
    expect(sync.canUndo).toBe(false);
    sync.undo(); // the first design: undo does not leave the app
    expect(history.at).toBe(0);
    sync.redo();
    sync.restore(apply);
    expect(shown().params.w_r_rad_s).toBe(2000);
    expect(history.calls.filter((call) => call === "push")).toHaveLength(2);
    expect(history.entries).toHaveLength(3);
    // a new change after going back drops the designs ahead, as a browser does
    sync.write(withWr(5000));
    expect(history.entries.map((entry) => decodeDesign(entry.hash, defaults, spec).design.params.w_r_rad_s))
      .toEqual([1317, 2000, 5000]);
  });

  it("a hash edited in the address bar is applied and becomes an undoable entry", () => {
    const { history, sync, apply, shown } = setup();
    sync.write(defaults);
    history.entries.push({ state: null, hash: encodeDesign(withWr(777)) });
    history.at = 1;
    sync.restore(apply);
    expect(shown().params.w_r_rad_s).toBe(777);
    expect(sync.canUndo).toBe(true);
    expect(history.entries[1].state).toEqual({ resetlabIndex: 1 });
  });
});

describe("undo keys", () => {
  const key = (key: string, mods: Partial<Record<"ctrlKey" | "metaKey" | "shiftKey" | "altKey", boolean>> = {}) =>
    undoKey({ key, ctrlKey: false, metaKey: false, shiftKey: false, altKey: false, ...mods });
  it("Ctrl+Z undoes, Ctrl+Shift+Z and Ctrl+Y redo, plain keys do nothing", () => {
    expect(key("z", { ctrlKey: true })).toBe("undo");
    expect(key("Z", { ctrlKey: true, shiftKey: true })).toBe("redo");
    expect(key("y", { ctrlKey: true })).toBe("redo");
    expect(key("z", { metaKey: true })).toBe("undo");
    expect(key("z")).toBeNull();
    expect(key("z", { ctrlKey: true, altKey: true })).toBeNull();
  });

  it("leave text fields to the browser's own undo, not sliders and checkboxes", () => {
    const element = (tagName: string, type?: string) => ({ tagName, type, isContentEditable: false }) as never;
    expect(isTextEntry(element("INPUT", "number"))).toBe(true);
    expect(isTextEntry(element("INPUT", "text"))).toBe(true);
    expect(isTextEntry(element("TEXTAREA"))).toBe(true);
    expect(isTextEntry(element("INPUT", "range"))).toBe(false);
    expect(isTextEntry(element("INPUT", "checkbox"))).toBe(false);
    expect(isTextEntry(element("BUTTON"))).toBe(false);
    expect(isTextEntry(null)).toBe(false);
  });
});
