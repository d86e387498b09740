// The simulated closed-loop curves in the pseudo-sensitivity plot: the curves (solid, drawn over the plot), the
// bands where the simulation does not reset twice per period (shaded, with a legend listing them), and the
// resets per period and peaks at the cursor's frequency.

import uPlot from "uplot";
import { formatNumber, freqHzToDisplay, unitLabel } from "../numeric";
import { resetBands, type ResetBand } from "../session/sweeps";
import type { FrequencyUnit } from "../state";
import type { ClosedLoopCheckPoint } from "../types";
import { el, setAttr, setText } from "./dom";

/** One shown controller's simulated curve. */
export interface SimulatedSeries {
  id: string;
  name: string;
  colour: string;
  points: ClosedLoopCheckPoint[];
  bands: ResetBand[];
}

/** The series of shown controllers from their simulated points (ascending frequency). */
export function simulatedSeries(id: string, name: string, colour: string, points: ClosedLoopCheckPoint[]):
  SimulatedSeries {
  return { id, name, colour, points, bands: resetBands(points) };
}

/** `#rrggbb` with an alpha. */
export function faded(colour: string, alpha = "99"): string {
  return /^#[0-9a-f]{6}$/i.test(colour) ? colour + alpha : colour;
}

/** The union of `bands`, as disjoint bands in ascending order. */
export function unionOf(bands: readonly ResetBand[]): ResetBand[] {
  const out: ResetBand[] = [];
  for (const band of [...bands].sort((a, b) => a.fromHz - b.fromHz)) {
    const last = out[out.length - 1];
    if (last && band.fromHz <= last.toHz) last.toHz = Math.max(last.toHz, band.toHz);
    else out.push({ ...band });
  }
  return out;
}

/** Shading where any shown controller breaks the two-resets assumption, a strip per controller, then the curves. */
export function drawSimulated(u: uPlot, series: readonly SimulatedSeries[], units: FrequencyUnit): void {
  const ctx = u.ctx;
  const ratio = uPlot.pxRatio;
  const { left, top, width, height } = u.bbox;
  const xOf = (freqHz: number) => u.valToPos(freqHzToDisplay(freqHz, units), "x", true);
  ctx.save();
  ctx.beginPath();
  ctx.rect(left, top, width, height);
  ctx.clip();
  ctx.fillStyle = "rgba(220, 40, 40, 0.10)";
  for (const band of unionOf(series.flatMap((s) => s.bands))) {
    ctx.fillRect(xOf(band.fromHz), top, xOf(band.toHz) - xOf(band.fromHz), height);
  }
  const strip = 4 * ratio;
  series.filter((s) => s.bands.length > 0).forEach((s, row) => {
    ctx.fillStyle = faded(s.colour, "cc");
    for (const band of s.bands) {
      ctx.fillRect(xOf(band.fromHz), top + height - (row + 1) * (strip + ratio), xOf(band.toHz) - xOf(band.fromHz), strip);
    }
  });
  ctx.lineWidth = 1.5 * ratio;
  ctx.setLineDash([]);
  for (const s of series) {
    ctx.strokeStyle = s.colour;
    ctx.beginPath();
    let drawing = false;
    for (const point of s.points) {
      const db = point.simulated_peak_db;
      if (db === null || !Number.isFinite(db)) {
        drawing = false;
        continue;
      }
      const x = xOf(point.freq_hz);
      const y = u.valToPos(db, "y", true);
      if (drawing) ctx.lineTo(x, y);
      else ctx.moveTo(x, y);
      drawing = true;
    }
    ctx.stroke();
    ctx.fillStyle = s.colour;
    for (const point of s.points) {
      const db = point.simulated_peak_db;
      if (db === null || !Number.isFinite(db)) continue;
      ctx.beginPath();
      ctx.arc(xOf(point.freq_hz), u.valToPos(db, "y", true), 1.8 * ratio, 0, 2 * Math.PI);
      ctx.fill();
    }
  }
  ctx.restore();
}

const hz = (value: number) => formatNumber(value, 3);

/** The legend of the shading: the bands per controller, each a `[data-reset-band]` with its edges in Hz. */
export function renderBandLegend(host: HTMLElement, series: readonly SimulatedSeries[]): void {
  const broken = series.filter((s) => s.bands.length > 0);
  if (series.length === 0 || series.every((s) => s.points.length === 0)) {
    host.replaceChildren();
    return;
  }
  const items = broken.flatMap((s, i) => [
    ...(i > 0 ? ["; "] : []),
    el("span", { class: "band-controller" }, `${s.name} `),
    ...s.bands.flatMap((band, j) => [
      ...(j > 0 ? [", "] : []),
      el("span", { "data-reset-band": "", "data-controller": s.id, "data-from-hz": String(band.fromHz),
        "data-to-hz": String(band.toHz) }, `${hz(band.fromHz)}–${hz(band.toHz)} Hz`),
    ]),
  ]);
  const swatch = el("span", { class: "swatch band-swatch", "aria-hidden": "true" });
  host.replaceChildren(swatch, broken.length
    ? "Shaded: the simulation resets ≠ 2 times per period, so the HOSIDF prediction's assumption fails (a strip " +
      "per controller at the bottom): "
    : "Every simulated frequency resets twice per period: the HOSIDF assumption holds on 1 Hz–1 kHz.", ...items);
}

/** The simulated point of `s` nearest to `freqHz` (log distance), if any. */
function nearest(s: SimulatedSeries, freqHz: number): ClosedLoopCheckPoint | null {
  let best: ClosedLoopCheckPoint | null = null;
  for (const point of s.points) {
    if (!best || Math.abs(Math.log(point.freq_hz / freqHz)) < Math.abs(Math.log(best.freq_hz / freqHz))) best = point;
  }
  return best;
}

const db = (value: number | null) => (value === null || !Number.isFinite(value) ? "—" : `${formatNumber(value, 3)} dB`);

/** The resets per period and the simulated vs predicted peak of each shown controller near `freqHz`. */
export function renderHover(host: HTMLElement, series: readonly SimulatedSeries[], freqHz: number | null,
  units: FrequencyUnit): void {
  const withPoints = series.filter((s) => s.points.length > 0);
  if (freqHz === null || withPoints.length === 0) {
    host.removeAttribute("data-freq-hz");
    setText(host, withPoints.length ? "Hover the plot for the resets per period at a frequency." : "");
    return;
  }
  setAttr(host, "data-freq-hz", String(freqHz));
  const entries = withPoints.flatMap((s) => {
    const point = nearest(s, freqHz);
    if (!point) return [];
    const resets = point.resets_per_period;
    const swatch = el("span", { class: "swatch", "aria-hidden": "true" });
    swatch.style.background = s.colour;
    return [el("span", { class: point.resets_as_assumed ? "hover-entry" : "hover-entry warning",
      "data-hover-controller": s.id, "data-freq-hz": String(point.freq_hz),
      "data-resets-per-period": resets === null ? "" : String(resets), "data-converged": String(point.converged) },
    swatch, `${s.name}: ${resets === null || !Number.isFinite(resets) ? "—" : formatNumber(resets, 3)} resets/period, ` +
      `simulated ${db(point.simulated_peak_db)} vs predicted ${db(point.predicted_peak_db)}` +
      // a lane stopped at its cap: its peak still carries part of the transient
      (point.converged ? "" : ` (not settled after ${formatNumber(point.settled_s, 2)} s)`))];
  });
  host.replaceChildren(
    `at ${formatNumber(freqHzToDisplay(freqHz, units), 3)} ${unitLabel(units)} (nearest simulated point): `,
    ...entries.flatMap((entry, i) => (i > 0 ? [" · ", entry] : [entry])));
}
