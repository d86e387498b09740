// CSV export of the current frequency curves (one row per frequency, columns per controller).

import { magnitudeDb, phaseDeg, sensitivityDb, unwrapDeg, type Curve } from "./numeric";
import type { AnalyzeResponse } from "./types";

const PHASE_ANCHOR_DEG = -90;

export function frequencyCurvesCsv(analysis: AnalyzeResponse, ids: string[], harmonicN: number): string {
  const columns: { header: string; values: Curve }[] = [
    { header: "freq_hz", values: analysis.freq_hz },
    { header: "w_rad_s", values: analysis.freq_hz.map((f) => 2 * Math.PI * f) },
  ];
  for (const result of analysis.results.filter((r) => ids.includes(r.id))) {
    columns.push(
      { header: `${result.id}_loop_mag_db`, values: magnitudeDb(result.loop) },
      { header: `${result.id}_loop_phase_deg`, values: unwrapDeg(phaseDeg(result.loop), PHASE_ANCHOR_DEG) },
      { header: `${result.id}_sensitivity_db`, values: sensitivityDb(result.loop) },
      { header: `${result.id}_df_mag_db`, values: magnitudeDb(result.df) },
    );
    const harmonic = result.hosidf[String(harmonicN)];
    if (harmonic) columns.push({ header: `${result.id}_hosidf${harmonicN}_mag_db`, values: magnitudeDb(harmonic) });
  }
  const lines = [columns.map((c) => c.header).join(",")];
  for (let i = 0; i < analysis.freq_hz.length; i++) {
    lines.push(columns.map((c) => (c.values[i] === null || c.values[i] === undefined ? "" : String(c.values[i]))).join(","));
  }
  return lines.join("\n") + "\n";
}

export { PHASE_ANCHOR_DEG };
