// The page: header with the toolbar and the busy indicator, the controls on the left, the plots and tables on
// the right; and the charts in their grids.

import { HARMONIC_ORDERS, type FrequencyUnit, type HarmonicOrder } from "../state";
import { LineChart, NyquistChart } from "./charts";
import type { Charts } from "./drawing";
import { el } from "./dom";
import type { FrequencyFocus } from "./focus";

export interface ToolbarActions {
  units(units: FrequencyUnit): void;
  harmonic(n: HarmonicOrder): void;
  defaults(): void;
  copyLink(): void;
  save(): void;
  load(file: File): Promise<void>;
  exportCsv(): void;
}

export interface Layout {
  busy: HTMLElement;
  banner: HTMLElement;
  notice: HTMLElement;
  sections: Record<"params" | "design" | "controllers" | "plant" | "scenario" | "export", HTMLElement>;
  frequencyGrid: HTMLElement;
  /** Above the Bode plots, across the grid: the view's controls and the live margins strip. */
  bodeStrip: HTMLElement;
  timeGrid: HTMLElement;
  hosts: Record<"margins" | "timeMetrics" | "vibration" | "tune" | "stage", HTMLElement>;
}

export function buildLayout(root: HTMLElement, actions: ToolbarActions): Layout {
  const busy = el("div", { id: "busy", class: "busy", role: "status", "aria-live": "polite" }, "idle");
  const banner = el("div", { id: "api-error", class: "banner error", role: "alert", hidden: true });
  const notice = el("div", { id: "notice", class: "banner notice", role: "status", hidden: true });
  const header = el("header", { class: "app-header" }, el("h1", {}, "ResetLab"),
    el("span", { class: "subtitle" }, "loop shaping of reset controllers (Akyüz, Saikumar & HosseinNia 2019)"),
    buildToolbar(actions), busy);

  const section = (title: string) =>
    el("section", { class: "panel-section", "aria-label": title }, el("h2", {}, title));
  const sections = {
    params: section("Parameters"), design: section("CgLp design helper"), controllers: section("Controllers"),
    plant: section("Plant"), scenario: section("Vibration scenario"), export: section("Export controller"),
  };
  const aside = el("aside", { class: "controls", "aria-label": "Controls" }, sections.params, sections.design,
    sections.controllers, sections.plant, sections.scenario, sections.export);

  const bodeStrip = el("div", { class: "bode-strip", "data-panel": "bode-strip" });
  const frequencyGrid = el("div", { class: "chart-grid" }, bodeStrip);
  const timeGrid = el("div", { class: "chart-grid" });
  const tableHost = () => el("div", { class: "table-host" });
  // the margins table is a full row of the frequency grid, right under the Bode plots (see buildCharts)
  const hosts = { margins: el("div", { class: "table-host grid-row", "data-host": "margins" }), timeMetrics: tableHost(),
    vibration: tableHost(), tune: tableHost(), stage: el("div", {}) };
  const main = el("main", { class: "plots" }, banner, notice,
    el("h2", {}, "Frequency domain (describing function)"), frequencyGrid,
    el("h2", {}, "Time domain (closed-loop simulation at 10 kHz)"), timeGrid, hosts.timeMetrics,
    el("h2", {}, "Vibration matrix (paper Table 1)"), hosts.vibration,
    el("h2", {}, "Tune CgLp for the vibration spectrum"), hosts.tune,
    el("h2", {}, "Stage in 3D"), hosts.stage);
  root.replaceChildren(header, el("div", { class: "layout" }, aside, main));
  return { busy, banner, notice, sections, frequencyGrid, bodeStrip, timeGrid, hosts };
}

function buildToolbar(actions: ToolbarActions): HTMLElement {
  const unitsGroup = el("div", { class: "segmented", role: "radiogroup", "aria-label": "Frequency unit" });
  for (const [value, text] of [["hz", "Hz"], ["rad_s", "rad/s"]] as const) {
    const id = `units-${value}`;
    const radio = el("input", { type: "radio", name: "units", id, value, "data-units": value });
    radio.addEventListener("change", () => {
      if (radio.checked) actions.units(value);
    });
    unitsGroup.append(radio, el("label", { for: id }, text));
  }
  const harmonicSelect = el("select", { id: "harmonic-n", "data-harmonic": "" },
    ...HARMONIC_ORDERS.map((n) => el("option", { value: n }, `n = ${n}`)));
  harmonicSelect.addEventListener("change", () => actions.harmonic(Number(harmonicSelect.value) as HarmonicOrder));

  const button = (action: string, text: string, title: string, onClick: () => void) => {
    const b = el("button", { type: "button", "data-action": action, title }, text);
    b.addEventListener("click", onClick);
    return b;
  };
  const loadInput = el("input", { type: "file", accept: ".json,application/json", id: "load-design",
    "data-action": "load", class: "visually-hidden" });
  loadInput.addEventListener("change", async () => {
    const file = loadInput.files?.[0];
    if (!file) return;
    await actions.load(file);
    loadInput.value = "";
  });
  return el("div", { class: "toolbar" },
    el("span", { class: "toolbar-label" }, "units"), unitsGroup,
    el("label", { for: "harmonic-n", class: "toolbar-label" }, "harmonic"), harmonicSelect,
    button("defaults", "paper defaults", "Reset every parameter to the paper's §4.1 values", actions.defaults),
    button("copy-link", "copy link", "Copy a link to this design", actions.copyLink),
    button("save", "save design", "Download the design as JSON", actions.save),
    el("label", { for: "load-design", class: "button", tabindex: 0, role: "button",
      title: "Load a design JSON file" }, "load design"), loadInput,
    button("export-csv", "export CSV", "Download the current frequency curves", actions.exportCsv),
  );
}

/** The frequency plots (sharing a cursor) and the time plots, in their grids. */
export function buildCharts(layout: Layout, onToggle: (id: string, shown: boolean) => void, focus: FrequencyFocus):
  Charts {
  const frequencyChart = (key: string, title: string, yLabel: string, heightPx = 260, clamp: [number?, number?] = [],
    extra: { hint?: string; referenceLines?: { value: number; label: string }[]; yIncrs?: number[] } = {}) =>
    new LineChart(layout.frequencyGrid, { key, title, yLabel, logX: true, heightPx, syncKey: "frequency", onToggle,
      yClampMin: clamp[0], yClampMax: clamp[1], focus, ...extra });
  const zeroDb = [{ value: 0, label: "0 dB" }];
  const zoomHint = "drag to zoom, double-click resets";
  const timeChart = (key: string, title: string, yLabel: string, logX = false) =>
    new LineChart(layout.timeGrid, { key, title, yLabel, logX, heightPx: 240, spanGaps: true, onToggle });
  const magnitude = frequencyChart("bode-magnitude", "Open loop |L| = |DF·P|", "|L| (dB)", 300, [-120, 200],
    { hint: "drag a handle, or across to zoom", referenceLines: zeroDb });
  const phase = frequencyChart("bode-phase", "Open loop phase ∠L, in (−360°, 0°] at the crossover", "∠L (°)", 300, [], {
    hint: zoomHint, yIncrs: [5, 15, 30, 45, 90, 180, 360, 720, 1440], referenceLines: [-180, -540, 180].map((value) => ({ value, label: `${value}°`.replace("-", "−") })) });
  layout.frequencyGrid.append(layout.hosts.margins); // the margins right under the Bode plots, a full row
  return {
    magnitude,
    phase,
    harmonic: frequencyChart("harmonic", "Harmonic", "dB", 240, [-200, 200], { hint: zoomHint }),
    sensitivity: frequencyChart("sensitivity", "Sensitivity |1/(1+L)|, DF: the first-harmonic approximation", "|S| (dB)", 240, [-150, 40],
      { hint: zoomHint, referenceLines: zeroDb }),
    nyquist: new NyquistChart(layout.frequencyGrid, { key: "nyquist", title: "Nyquist of the DF loop L", heightPx: 280 }),
    step: timeChart("step", "Step response (reference 1 µm)", "y (µm)"),
    sine: timeChart("sine-error", "Error, sine scenario", "e (µm)"),
    cpsd: timeChart("cpsd", "Cumulative PSD of e, band-limited noise", "µm²", true),
  };
}
