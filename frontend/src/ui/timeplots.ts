// Drawing the simulations: the time plots (step, sine error, cumulative PSD) and the time-domain metrics.

import uPlot from "uplot";
import type { ControllerStyle } from "../controllers";
import { freqHzToDisplay, unitLabel } from "../numeric";
import type { TimeChannelName } from "../session/requests";
import { FRF_NO_TIME_MODEL, plantSupportsTimeDomain, USE_A_MODEL, type DesignState } from "../state";
import type { SimulateResponse, SimulationResult } from "../types";
import type { CurveSpec, LineChart } from "./charts";
import type { TimeMetricsTable } from "./tables";

export interface TimeCharts {
  step: LineChart;
  sine: LineChart;
  cpsd: LineChart;
}

/** The chart of time plot `name`. */
export function timeChart(charts: TimeCharts, name: TimeChannelName): LineChart {
  return name === "step" ? charts.step : name === "sine" ? charts.sine : charts.cpsd;
}

export interface TimePlotTargets {
  charts: TimeCharts;
  timeMetrics: TimeMetricsTable;
}

type CurveStyle = (id: string, index: number) => ControllerStyle;

export class TimePlots {
  constructor(private readonly curveStyle: CurveStyle, private readonly targets: TimePlotTargets) {}

  /** The time plots say why they are off for a plant without a time-domain model, and are cleared. */
  updateTimeMessages(design: DesignState): void {
    const { charts, timeMetrics } = this.targets;
    const allowed = plantSupportsTimeDomain(design.plant);
    const message = allowed ? null : `Time-domain plots are off: ${FRF_NO_TIME_MODEL} to simulate (${USE_A_MODEL}).`;
    for (const chart of [charts.step, charts.sine, charts.cpsd]) chart.setMessage(message);
    if (!allowed) {
      charts.step.clear();
      charts.sine.clear();
      charts.cpsd.clear();
      timeMetrics.render({}, design);
    }
  }

  /** Time plot `name` from `simulations[name]`, and the time-domain metrics of all three. */
  drawTime(name: TimeChannelName, simulations: Partial<Record<TimeChannelName, SimulateResponse>>,
    design: DesignState): void {
    const response = simulations[name];
    if (!response || !plantSupportsTimeDomain(design.plant)) return;
    const results = response.results;
    const chart = timeChart(this.targets.charts, name);
    const styled = (result: SimulationResult, index: number) => {
      const style = this.curveStyle(result.id, index);
      return { id: result.id, label: result.stable ? style.name : `${style.name} (unstable)`, colour: style.colour,
        dash: style.dash, show: design.visible[result.id] ?? true };
    };
    // Each controller has its own sample times (min/max decimation); uPlot.join aligns them on one x.
    const tables = results.map((result): uPlot.AlignedData => {
      if (name === "noise") {
        const psd = result.cumulative_psd ?? { freq_hz: [], value: [] };
        const keep = psd.freq_hz.flatMap((f, i) => (f !== null && f > 0 ? [i] : [])); // log axis: drop DC
        if (keep.length === 0) return [[1], [null]];
        return [keep.map((i) => freqHzToDisplay(psd.freq_hz[i]!, design.units)),
          keep.map((i) => (result.stable ? psd.value[i] : null))];
      }
      const timeS = result.t_s as number[]; // sample times are finite
      if (timeS.length === 0) return [[0], [null]];
      const signal = (name === "step" ? result.y : result.e) ?? timeS.map(() => null);
      return [timeS, result.stable ? signal : timeS.map(() => null)];
    });
    const joined = uPlot.join(tables);
    const curves = results.map((result, index): CurveSpec => ({ ...styled(result, index),
      values: joined[index + 1] as CurveSpec["values"] }));
    const xLabel = name === "noise" ? `frequency (${unitLabel(design.units)})` : "time (s)";
    if (name === "sine") {
      chart.card.querySelector("h3")!.textContent =
        `Error e, ${design.scenario.sineFreqHz} Hz sine ${design.scenario.target} (${design.scenario.target === "reference" ? "µm" : "V"} amplitude ${design.scenario.sineAmplitude})`;
    }
    chart.render(joined[0] as number[], curves, xLabel);
    this.targets.timeMetrics.render({ step: simulations.step?.results, sine: simulations.sine?.results,
      noise: simulations.noise?.results }, design);
  }
}
