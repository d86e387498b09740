// CSV export of the current frequency curves (one row per frequency, columns per controller): the DF loop
// (magnitude, phase anchored at the first gain crossover in (−360°, 0°] as plotted), |S|, the DF and every
// computed harmonic (magnitude and phase) of each controller.

import { loopPhaseDeg } from "./loopmetrics";
import { magnitudeDb, phaseDeg, sensitivityDb, unwrapDeg, type Curve } from "./numeric";
import type { AnalyzeResponse, ComplexSeries } from "./types";

/** Phase of a controller's DF or harmonic: unwrapped along frequency, its first point in (−180°, 180°]. */
function controllerPhaseDeg(series: ComplexSeries): Curve {
  const phase = unwrapDeg(phaseDeg(series), 0);
  return phase.map((value, i) => (series.re[i] === 0 && series.im[i] === 0 ? null : value)); // no phase at zero
}

export function frequencyCurvesCsv(analysis: AnalyzeResponse, ids: string[]): string {
  const columns: { header: string; values: Curve }[] = [
    { header: "freq_hz", values: analysis.freq_hz },
    { header: "w_rad_s", values: analysis.freq_hz.map((f) => 2 * Math.PI * f) },
  ];
  for (const result of analysis.results.filter((r) => r.id !== null && ids.includes(r.id))) {
    columns.push(
      { header: `${result.id}_loop_mag_db`, values: magnitudeDb(result.loop) },
      { header: `${result.id}_loop_phase_deg`, values: loopPhaseDeg(result) },
      { header: `${result.id}_sensitivity_db`, values: sensitivityDb(result.loop) },
      { header: `${result.id}_df_mag_db`, values: magnitudeDb(result.df) },
      { header: `${result.id}_df_phase_deg`, values: controllerPhaseDeg(result.df) },
    );
    const orders = Object.keys(result.hosidf).map(Number).filter(Number.isFinite).sort((a, b) => a - b);
    for (const n of orders) {
      const harmonic = result.hosidf[String(n)];
      columns.push(
        { header: `${result.id}_hosidf${n}_mag_db`, values: magnitudeDb(harmonic) },
        { header: `${result.id}_hosidf${n}_phase_deg`, values: controllerPhaseDeg(harmonic) },
      );
    }
  }
  const lines = [columns.map((c) => c.header).join(",")];
  for (let i = 0; i < analysis.freq_hz.length; i++) {
    lines.push(columns.map((c) => (c.values[i] === null || c.values[i] === undefined ? "" : String(c.values[i]))).join(","));
  }
  return lines.join("\n") + "\n";
}
