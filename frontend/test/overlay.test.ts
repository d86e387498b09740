import { describe, expect, it } from "vitest";
import type uPlot from "uplot";
import { extent, partlyChanged, reusingPaths } from "../src/ui/overlay";

/** The parts of a uPlot instance a path builder reads. */
function fakePlot(data: unknown[], xRange = [1, 10], yRange = [-20, 20]) {
  return {
    data,
    scales: { x: { min: xRange[0], max: xRange[1] }, y: { min: yRange[0], max: yRange[1] } },
    bbox: { left: 10, top: 5, width: 600, height: 240 },
  } as unknown as uPlot;
}

describe("reusingPaths", () => {
  const counting = () => {
    const built: number[] = [];
    const builder: uPlot.Series.PathBuilder = (_u, seriesIdx) => {
      built.push(seriesIdx);
      return { stroke: null };
    };
    return { built, paths: reusingPaths(builder, (u, i) => [u.data[0], u.data[i]]) };
  };

  it("hands back a series' paths while its arrays, scales and box are the same", () => {
    const { built, paths } = counting();
    const x = [1, 2, 3];
    const a = [0, 1, 2];
    const b = [5, 6, 7];
    const first = paths(fakePlot([x, a, b]), 1, 0, 2);
    paths(fakePlot([x, a, b]), 2, 0, 2);
    // the next answer: series 2 recomputed (a new array), series 1 kept
    const again = paths(fakePlot([x, a, [5, 6, 8]]), 1, 0, 2);
    paths(fakePlot([x, a, [5, 6, 8]]), 2, 0, 2);
    expect(again).toBe(first);
    expect(built).toEqual([1, 2, 2]);
  });

  it("rebuilds when a scale, the box, the x array or the index range changes", () => {
    const { built, paths } = counting();
    const x = [1, 2, 3];
    const a = [0, 1, 2];
    paths(fakePlot([x, a]), 1, 0, 2);
    paths(fakePlot([x, a], [1, 10], [-30, 20]), 1, 0, 2); // y range
    paths(fakePlot([x, a], [2, 10], [-30, 20]), 1, 0, 2); // x range (a zoom)
    const wider = fakePlot([x, a], [2, 10], [-30, 20]);
    (wider.bbox as { width: number }).width = 800; // resize
    paths(wider, 1, 0, 2);
    paths(fakePlot([[1, 2, 3], a], [2, 10], [-30, 20]), 1, 0, 2); // new x (e.g. Hz -> rad/s)
    paths(fakePlot([[1, 2, 3], a], [2, 10], [-30, 20]), 1, 1, 2); // index range
    expect(built).toEqual([1, 1, 1, 1, 1, 1]);
  });

  it("compares each array a series is drawn from (xy series)", () => {
    const built: number[] = [];
    const paths = reusingPaths((_u, i) => {
      built.push(i);
      return { stroke: null };
    }, (u, i) => [...(u.data[i] as unknown as number[][])]);
    const re = [0, 1];
    const im = [1, 0];
    paths(fakePlot([null, [re, im]]), 1, 0, 1);
    paths(fakePlot([null, [re, im]]), 1, 0, 1); // a new pair of the same arrays: kept
    paths(fakePlot([null, [re, [1, 1]]]), 1, 0, 1);
    expect(built).toEqual([1, 1]);
  });
});

describe("partlyChanged", () => {
  it("lists the changed shown series (1-based, as uPlot counts them) when some but not all changed", () => {
    expect(partlyChanged([false, false, true])).toEqual([3]);
    expect(partlyChanged([true, null, false, true])).toEqual([1, 4]);
  });

  it("is null when nothing or every shown series changed (uPlot redraws as usual)", () => {
    expect(partlyChanged([false, false])).toBeNull();
    expect(partlyChanged([true, true])).toBeNull();
    expect(partlyChanged([true, null, true])).toBeNull(); // the hidden one does not count
    expect(partlyChanged([])).toBeNull();
  });
});

describe("extent", () => {
  it("is the smallest and largest value in the index range, nulls skipped", () => {
    expect(extent([5, null, -2, 7, 100], 0, 3)).toEqual([-2, 7]);
    expect(extent([null, null], 0, 1)).toEqual([Infinity, -Infinity]);
  });

  it("is kept per array and index range", () => {
    const values = [1, 2, 3];
    expect(extent(values, 0, 2)).toEqual([1, 3]);
    values[0] = -9; // the app never changes a drawn array: the kept extent shows it was not scanned again
    expect(extent(values, 0, 2)).toEqual([1, 3]);
    expect(extent(values, 0, 1)).toEqual([-9, 2]);
  });
});
