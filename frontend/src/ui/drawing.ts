// Drawing the analysis: the frequency plots (Bode magnitude and phase, harmonic, sensitivity, Nyquist) with the
// margins and closed-loop panels. The time plots are drawn by timeplots.ts.

import { isIdenticallyZero, magnitudeDb, sensitivityDb, unitLabel, freqHzToDisplay } from "../numeric";
import { controllerStyle } from "../controllers";
import { loopPhaseDeg } from "../loopmetrics";
import { perObject } from "../memo";
import type { DesignState, FrequencyUnit } from "../state";
import type { AnalyzeResponse, AnalyzeResult, PresetController } from "../types";
import type { LineChart, NyquistChart } from "./charts";
import type { CurveSpec } from "./charts";
import type { ClosedLoopPanel } from "./closedloop";
import { setText } from "./dom";
import type { BodePanel } from "./margins";
import type { MarginsTable } from "./tables";

// The curves of controllers an answer did not recompute stay the same arrays, so the charts reuse their paths.
const magnitudeDbOf = perObject(magnitudeDb);
/** The loop phase anchored at the first gain crossover in (−360°, 0°] (the server's, when sent), per loop. */
const anchoredPhases = new WeakMap<object, CurveSpec["values"]>();
function anchoredPhaseOf(result: AnalyzeResult): CurveSpec["values"] {
  let phase = anchoredPhases.get(result.loop);
  if (!phase) {
    phase = loopPhaseDeg(result);
    anchoredPhases.set(result.loop, phase);
  }
  return phase;
}
const sensitivityDbOf = perObject(sensitivityDb);

export interface Charts {
  magnitude: LineChart;
  phase: LineChart;
  harmonic: LineChart;
  sensitivity: LineChart;
  nyquist: NyquistChart;
  step: LineChart;
  sine: LineChart;
  cpsd: LineChart;
}

/** The charts an analysis redraws. */
export const frequencyCharts = (charts: Charts) =>
  [charts.magnitude, charts.phase, charts.harmonic, charts.sensitivity, charts.nyquist];

export interface DrawingTargets {
  charts: Charts;
  margins: MarginsTable;
  closedLoop: ClosedLoopPanel;
  /** The margins strip, the Bode markers and the frequency plots' view. */
  bode: BodePanel;
}

export class Drawing {
  private displayedGrid: { freqHz: number[]; units: FrequencyUnit; x: number[] } | null = null;

  constructor(private readonly controllers: PresetController[], private readonly targets: DrawingTargets) {}

  curveStyle(id: string, index: number) {
    const controller = this.controllers.find((c) => c.id === id);
    return controllerStyle(id, index, controller?.name);
  }

  /** The frequency plots, the margins and (from the last committed analysis) the closed-loop plot. */
  drawFrequency(analysis: AnalyzeResponse | null, closedLoopAnalysis: AnalyzeResponse | null, design: DesignState):
    void {
    if (!analysis) return;
    const { charts, margins, closedLoop, bode } = this.targets;
    const x = this.frequencyAxis(analysis.freq_hz, design.units);
    bode.update(analysis, design);
    const xLabel = `frequency (${unitLabel(design.units)})`;
    const curves = (values: (result: AnalyzeResponse["results"][number]) => CurveSpec["values"]) =>
      analysis.results.map((result, index): CurveSpec => {
        const style = this.curveStyle(result.id, index);
        return { id: result.id, label: style.name, colour: style.colour, dash: style.dash,
          values: values(result), show: design.visible[result.id] ?? true };
      });
    charts.magnitude.render(x, curves((r) => magnitudeDbOf(r.loop)), xLabel);
    charts.phase.render(x, curves(anchoredPhaseOf), xLabel);
    charts.sensitivity.render(x, curves((r) => sensitivityDbOf(r.loop)), xLabel);

    charts.nyquist.render(analysis.results.map((result, index) => {
      const style = this.curveStyle(result.id, index);
      return { id: result.id, label: style.name, colour: style.colour, dash: style.dash,
        re: result.loop.re, im: result.loop.im, show: design.visible[result.id] ?? true };
    }));
    margins.render(analysis.results, design);
    if (closedLoopAnalysis) closedLoop.render(closedLoopAnalysis, design);
    this.drawHarmonic(analysis, design, x, xLabel);
  }

  /** The frequency grid in display units: the last array while the grid and the units are the same. */
  private frequencyAxis(freqHz: number[], units: FrequencyUnit): number[] {
    const last = this.displayedGrid;
    if (last && last.units === units && last.freqHz.length === freqHz.length &&
      last.freqHz.every((f, i) => f === freqHz[i])) return last.x;
    const x = freqHz.map((f) => freqHzToDisplay(f, units));
    this.displayedGrid = { freqHz, units, x };
    return x;
  }

  /** n-th harmonic: the harmonic loop H_n(ω)·P(jnω) when the API sends it, else the controller's HOSIDF. */
  private drawHarmonic(analysis: AnalyzeResponse, design: DesignState, x: number[], xLabel: string): void {
    const n = String(design.harmonicN);
    if (!analysis.results.some((r) => r.hosidf[n] || r.harmonic_loops?.[n])) {
      return; // harmonic n not computed yet: the request for it is on its way
    }
    const withLoops = analysis.results.some((r) => r.harmonic_loops?.[n]);
    const resetResults = analysis.results.filter((r) => !isIdenticallyZero(r.harmonic_loops?.[n] ?? r.hosidf[n]));
    const harmonicCurves = resetResults.map((result): CurveSpec => {
      const index = analysis.results.indexOf(result);
      const style = this.curveStyle(result.id, index);
      const series = (withLoops ? result.harmonic_loops?.[n] : result.hosidf[n])!;
      return { id: result.id, label: style.name, colour: style.colour, dash: style.dash,
        values: magnitudeDbOf(series), show: design.visible[result.id] ?? true };
    });
    const chart = this.targets.charts.harmonic;
    setText(chart.card.querySelector("h3")!, withLoops
      ? `Harmonic n = ${n}: |H${n}(ω)·P(j${n}ω)| of the reset controllers`
      : `Harmonic n = ${n}: HOSIDF |H${n}(ω)| of the reset controllers`);
    chart.render(x, harmonicCurves, xLabel);
  }
}
