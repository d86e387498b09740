// The eight controllers of the paper (§4.1) with fixed colours. Names follow the paper; the API's
// GET /api/presets is the source of truth for which controllers exist and their display names.

export interface ControllerStyle {
  id: string;
  name: string;
  colour: string;
  dash?: number[];
}

export const CONTROLLER_STYLES: readonly ControllerStyle[] = [
  { id: "pid", name: "PID", colour: "#1f77b4" },
  { id: "pi2d", name: "PI²D", colour: "#ff7f0e" },
  { id: "picid", name: "PI(CI)D", colour: "#2ca02c" },
  { id: "c_iblpf", name: "C(IbLPF)", colour: "#d62728", dash: [6, 3] },
  { id: "c_ibhpf", name: "C(IbHPF)", colour: "#9467bd", dash: [6, 3] },
  { id: "c_lpf", name: "C(LPF)", colour: "#8c564b", dash: [2, 3] },
  { id: "c_hpf", name: "C(HPF)", colour: "#e377c2", dash: [2, 3] },
  { id: "cglp_pi2d", name: "CgLp-PI²D", colour: "#111111" },
];

const FALLBACK_COLOURS = ["#17becf", "#bcbd22", "#7f7f7f", "#aec7e8"];

export function controllerStyle(id: string, index = 0, name?: string): ControllerStyle {
  const known = CONTROLLER_STYLES.find((style) => style.id === id);
  if (known) return name ? { ...known, name } : known;
  return { id, name: name ?? id, colour: FALLBACK_COLOURS[index % FALLBACK_COLOURS.length] };
}
