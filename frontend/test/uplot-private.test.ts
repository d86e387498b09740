// @vitest-environment jsdom
// The uPlot internals ui/uplot-private.ts relies on, checked on a real uPlot instance (the DOM from jsdom, a
// canvas context that records nothing). A uPlot upgrade that renames or reshapes them fails here.

import { describe, expect, it } from "vitest";
import type uPlotType from "uplot";
import pkg from "../package.json";
import uplotPkg from "uplot/package.json";
import { hideSyncedCursor, replaceSeriesData } from "../src/ui/uplot-private";

/** A 2D context whose every method does nothing (jsdom has no canvas). */
function fakeContext(canvas: HTMLCanvasElement): CanvasRenderingContext2D {
  const methods = new Map<PropertyKey, () => unknown>();
  const state: Record<PropertyKey, unknown> = { canvas };
  return new Proxy(state, {
    get(target, key) {
      if (key in target) return target[key];
      if (key === "measureText") return () => ({ width: 10 });
      if (!methods.has(key)) methods.set(key, () => undefined);
      return methods.get(key);
    },
    set(target, key, value) {
      target[key] = value;
      return true;
    },
  }) as unknown as CanvasRenderingContext2D;
}

HTMLCanvasElement.prototype.getContext = function (this: HTMLCanvasElement) {
  return fakeContext(this);
} as unknown as typeof HTMLCanvasElement.prototype.getContext;
globalThis.Path2D ??= function Path2D() {
  return new Proxy({}, { get: () => () => undefined });
} as unknown as typeof Path2D;
window.matchMedia ??= (() => ({ addEventListener() {}, removeEventListener() {}, matches: false })) as
  unknown as typeof window.matchMedia;
// uPlot reads the pixel ratio (matchMedia) when it is loaded
const uPlot = (await import("uplot")).default;

/** uPlot draws a new plot in a microtask. */
const drawn = () => new Promise((resolve) => setTimeout(resolve, 0));

/** A line plot of two series whose path builder counts the paths it builds per series. */
async function linePlot(series: [number[], number[], number[]], sync?: string) {
  const built: number[] = [];
  const paths: uPlotType.Series.PathBuilder = (_u, i) => {
    built.push(i);
    return { stroke: new Path2D(), fill: null, clip: null };
  };
  const u = new uPlot({
    width: 400, height: 200, cursor: sync ? { sync: { key: sync } } : {},
    scales: { x: { time: false } },
    series: [{}, { paths }, { paths }],
  }, series, document.body);
  await drawn();
  return { u, built };
}

describe("uPlot version", () => {
  it("is the one uplot-private.ts was written against, pinned exactly", () => {
    expect(pkg.dependencies.uplot).toBe("1.6.32");
    expect(uplotPkg.version).toBe("1.6.32");
  });
});

describe("replaceSeriesData", () => {
  it("makes the new array the one uPlot draws from", async () => {
    const x = [1, 2, 3];
    const { u } = await linePlot([x, [0, 1, 2], [5, 6, 7]]);
    const fresh = [9, 9, 9];
    replaceSeriesData(u, 1, fresh);
    expect(u.data[1]).toBe(fresh);
    expect(u.data[0]).toBe(x);
    u.destroy();
  });

  it("drops that series' paths only: uPlot's next redraw rebuilds them from the new values", async () => {
    const { u, built } = await linePlot([[1, 2, 3], [0, 1, 2], [5, 6, 7]]);
    built.length = 0;
    u.batch(() => u.redraw(false)); // cached paths: nothing rebuilt
    expect(built).toEqual([]);
    replaceSeriesData(u, 1, [3, 2, 1]);
    u.batch(() => u.redraw(false));
    expect(built).toEqual([1]);
    u.destroy();
  });

  it("drops that series' extent: a rescale by uPlot sees the new values", async () => {
    const { u } = await linePlot([[1, 2, 3], [0, 1, 2], [5, 6, 7]]);
    expect(u.scales.y.max).toBeLessThan(100);
    replaceSeriesData(u, 1, [0, 500, 0]);
    // hiding another series ranges y again from the extents uPlot keeps per series
    u.batch(() => u.setSeries(2, { show: false }));
    expect(u.scales.y.max).toBeGreaterThanOrEqual(500);
    u.destroy();
  });

  it("drops the facets' extents in mode 2 (x/y series)", async () => {
    const u = new uPlot({
      mode: 2, width: 400, height: 200, scales: { x: { time: false } },
      series: [{}, { paths: () => null, facets: [{ scale: "x", auto: true }, { scale: "y", auto: true }] }],
    } as uPlotType.Options, [null, [[0, 1], [0, 1]]] as unknown as uPlotType.AlignedData, document.body);
    await drawn();
    const facets = u.series[1].facets as unknown as { min: number | null; max: number | null }[];
    expect(facets[1].max).toBe(1);
    replaceSeriesData(u, 1, [[0, 1], [0, 7]]);
    expect(facets.map((facet) => [facet.min, facet.max])).toEqual([[null, null], [null, null]]);
    u.destroy();
  });
});

describe("hideSyncedCursor", () => {
  it("moves the cursor off this plot and off the plots synced with it", async () => {
    const a = await linePlot([[1, 2, 3], [0, 1, 2], [5, 6, 7]], "private-test");
    const b = await linePlot([[1, 2, 3], [0, 1, 2], [5, 6, 7]], "private-test");
    a.u.setCursor({ left: 100, top: 50 });
    b.u.setCursor({ left: 100, top: 50 });
    hideSyncedCursor(a.u);
    expect(a.u.cursor.left).toBeLessThan(0);
    expect(b.u.cursor.left).toBeLessThan(0);
    a.u.destroy();
    b.u.destroy();
  });
});
