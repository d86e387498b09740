// The one place that reaches into uPlot's internals, for CurveOverlay (ui/overlay.ts) and the Bode handles.
// Written against uPlot 1.6.32, the exact version pinned in package.json; test/uplot-private.test.ts fails when
// an upgrade changes what is used here: series' `_paths`, `min`/`max` (facets' in mode 2), `u.data` being the
// array uPlot draws from, and setCursor's undocumented third argument (publish to the synced plots).

import type uPlot from "uplot";

/** The per-series caches uPlot's own setData drops (not in its types). */
interface SeriesCaches {
  _paths?: unknown;
  min?: number | null;
  max?: number | null;
  facets?: { min?: number | null; max?: number | null }[];
}

/**
 * Make `values` series `i`'s data without a redraw, dropping uPlot's caches of that series (its paths and the
 * extent of its values) as setData does, so that a redraw uPlot makes by itself draws the new values.
 */
export function replaceSeriesData(u: uPlot, i: number, values: unknown): void {
  (u.data as unknown as unknown[])[i] = values;
  const series = u.series[i] as unknown as SeriesCaches;
  series._paths = null;
  series.min = series.max = null;
  series.facets?.forEach((facet) => { facet.min = facet.max = null; });
}

/** Move the cursor off the plot, and the cursors of the plots synced with it. */
export function hideSyncedCursor(u: uPlot): void {
  const setCursor = u.setCursor as (opts: { left: number; top: number }, fire: boolean, publish: boolean) => void;
  setCursor.call(u, { left: -10, top: -10 }, true, true);
}
