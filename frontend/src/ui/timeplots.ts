// Drawing the simulations: the time plots (step, sine error, cumulative PSD) and the time-domain metrics; each plot
// says what it was simulated with (encoder quantisation, measurement noise), the sine plot's y-range follows its
// steady state unless the design asks for the whole run.

import uPlot from "uplot";
import type { ControllerStyle } from "../controllers";
import { formatNumber, freqHzToDisplay, unitLabel } from "../numeric";
import { targetUnit } from "../scenariofields";
import { measurementCaption, STEADY_PERIODS, steadyRange } from "../timeview";
import type { TimeChannelName } from "../session/requests";
import { FRF_NO_TIME_MODEL, plantSupportsTimeDomain, USE_A_MODEL, type DesignState } from "../state";
import type { SimulateResponse, SimulationResult } from "../types";
import type { CurveSpec, LineChart } from "./charts";
import { el, setAttr, setText } from "./dom";
import type { TimeMetricsTable } from "./tables";
import "./controls.css";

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
  /** Under each time plot's title: the measurement chain it was simulated with (and the sine plot's y-range). */
  private readonly captions: Record<TimeChannelName, HTMLElement>;

  constructor(private readonly curveStyle: CurveStyle, private readonly targets: TimePlotTargets) {
    const caption = (name: TimeChannelName) => {
      const element = el("p", { class: "time-caption", "data-time-caption": name });
      const card = timeChart(targets.charts, name).card;
      const header = card.querySelector("header");
      if (header) header.after(element);
      else card.prepend(element);
      return element;
    };
    this.captions = { step: caption("step"), sine: caption("sine"), noise: caption("noise") };
  }

  /** The captions for `design`: what the time plots are simulated with. */
  updateCaptions(design: DesignState): void {
    const scenario = design.scenario;
    const chain = measurementCaption(scenario);
    setText(this.captions.step, chain);
    setText(this.captions.sine, `${chain}; y-range: ${scenario.sineYRange === "steady"
      ? `steady state (last ${STEADY_PERIODS} periods)` : "whole run"}`);
    setText(this.captions.noise, chain);
  }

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
    const scenario = design.scenario;
    if (name === "sine") {
      setText(chart.card.querySelector("h3")!, `Error e, ${formatNumber(scenario.sineFreqHz, 5)} Hz sine ` +
        `${scenario.target}, amplitude ${formatNumber(scenario.sineAmplitude, 5)} ${targetUnit(scenario)}`);
    }
    this.updateCaptions(design);
    chart.render(joined[0] as number[], curves, xLabel);
    if (name === "sine" && scenario.sineYRange === "steady") {
      // the start-up transient would set the range: the steady state's extent does
      const shown = curves.filter((curve) => curve.show).map((curve) => curve.values);
      const range = steadyRange(joined[0] as number[], shown, scenario.sineFreqHz);
      const u = chart.uplot;
      if (range && u) u.setScale("y", { min: range[0], max: range[1] });
      setAttr(chart.card, "data-y-range", range ? range.map((v) => v.toPrecision(6)).join(",") : "");
    } else if (name === "sine") {
      chart.card.removeAttribute("data-y-range");
    }
    this.targets.timeMetrics.render({ step: simulations.step?.results, sine: simulations.sine?.results,
      noise: simulations.noise?.results }, design);
  }
}
