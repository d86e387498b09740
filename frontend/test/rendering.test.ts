// @vitest-environment jsdom
import { describe, expect, it, vi } from "vitest";

vi.hoisted(() => { // uPlot asks for the device pixel ratio when it loads
  window.matchMedia ??= (() => ({ matches: false, addEventListener: () => undefined,
    removeEventListener: () => undefined })) as unknown as typeof window.matchMedia;
});
import { cellFlag, VibrationTable } from "../src/ui/tables";
import { renderBandLegend, renderHover, simulatedSeries, unionOf } from "../src/ui/simulated";
import type { ClosedLoopCheckPoint, TableCell } from "../src/types";
import { CHECK_POINT_REST, PRESETS } from "./fixtures";

const tick = () => new Promise((resolve) => setTimeout(resolve, 0));

function cell(preset: string, target: "reference" | "disturbance", freqHz: number, flag: string | null): TableCell {
  return { preset, target, freq_hz: freqHz, amplitude: 1, predicted_rms: 5, predicted_max: 9, measured_rms: 5,
    measured_max: 9, predicted_rms_ratio: 55, measured_rms_ratio: 1.06, predicted_max_ratio: 1, measured_max_ratio: 1,
    stable: true, flag };
}

describe("the vibration matrix", () => {
  it("marks a flagged cell (class, data-flag, the reason on hover) and leaves the others alone", async () => {
    const host = document.createElement("div");
    const reason = "a drifting hidden state: rare resets release bursts";
    const cells = [cell("c_ibhpf", "reference", 0.5, reason), cell("pid", "reference", 0.5, null),
      cell("picid", "reference", 10, null)];
    new VibrationTable(host, PRESETS.controllers, () => Promise.resolve(cells));
    host.querySelector<HTMLButtonElement>("[data-action=run-table]")!.click();
    for (let i = 0; i < 5; i++) await tick();
    const flagged = host.querySelectorAll("td[data-flag]");
    expect(flagged).toHaveLength(1);
    const td = flagged[0] as HTMLElement;
    expect(td.closest("tr")!.dataset.controller).toBe("c_ibhpf");
    expect(td.dataset.source).toBe("predicted");
    expect(td.dataset.target).toBe("reference");
    expect(td.dataset.freqHz).toBe("0.5");
    expect(td.dataset.flag).toBe(reason);
    expect(td.classList.contains("flagged")).toBe(true);
    expect(td.title).toContain(reason);
    expect(host.querySelectorAll("td.flagged")).toHaveLength(1);
    expect(host.querySelector("caption")!.textContent).toMatch(/more than 3×/);
  });

  it("reads flag only when it is a reason", () => {
    expect(cellFlag(cell("pid", "reference", 10, null))).toBeNull();
    expect(cellFlag(cell("pid", "reference", 10, ""))).toBeNull();
    expect(cellFlag(undefined)).toBeNull();
    expect(cellFlag({ ...cell("pid", "reference", 10, null), flag: undefined } as unknown as TableCell)).toBeNull();
  });
});

function point(freqHz: number, resets: number): ClosedLoopCheckPoint {
  return { freq_hz: freqHz, predicted_peak_db: -40, simulated_peak_db: -30, deviation_db: 10, resets_per_period: resets,
    resets_as_assumed: resets === 2, sim_freq_hz: freqHz, ...CHECK_POINT_REST };
}

describe("the simulated curves' legend and hover", () => {
  const picid = simulatedSeries("picid", "PI(CI)D", "#2ca02c", [point(1, 74), point(10, 14), point(100, 2)]);
  const cglp = simulatedSeries("cglp_pi2d", "CgLp-PI²D", "#111111", [point(1, 2), point(10, 6), point(100, 2)]);

  it("lists each band as [data-reset-band] with its edges", () => {
    const host = document.createElement("p");
    renderBandLegend(host, [picid, cglp]);
    const bands = [...host.querySelectorAll<HTMLElement>("[data-reset-band]")].map((b) =>
      [b.dataset.controller, Number(b.dataset.fromHz), Number(b.dataset.toHz)]);
    expect(bands[0]).toEqual(["picid", 1, Math.sqrt(1000)]);
    expect(bands[1][0]).toBe("cglp_pi2d");
    expect(host.textContent).toMatch(/resets ≠ 2 times per period/);
    expect(unionOf([...picid.bands, ...cglp.bands])).toEqual([{ fromHz: 1, toHz: Math.sqrt(1000) }]);
  });

  it("shows the resets per period and the simulated vs predicted peak nearest the cursor", () => {
    const host = document.createElement("p");
    renderHover(host, [picid, cglp], 9, "hz");
    const entry = host.querySelector<HTMLElement>("[data-hover-controller=picid]")!;
    expect(entry.dataset.resetsPerPeriod).toBe("14");
    expect(entry.dataset.freqHz).toBe("10");
    expect(entry.textContent).toMatch(/14 resets\/period, simulated -30 dB vs predicted -40 dB/);
    expect(entry.classList.contains("warning")).toBe(true);
    expect(entry.dataset.converged).toBe("true");
    expect(entry.textContent).not.toMatch(/not settled/);
    const unsettled = simulatedSeries("c_ibhpf", "C(IbHPF)", "#333333",
      [{ ...point(2, 74), converged: false, settled_s: 3.2 }]);
    renderHover(host, [unsettled], 2, "hz");
    const late = host.querySelector<HTMLElement>("[data-hover-controller=c_ibhpf]")!;
    expect(late.dataset.converged).toBe("false");
    expect(late.textContent).toMatch(/\(not settled after 3\.2 s\)$/);
    renderHover(host, [picid], null, "hz");
    expect(host.hasAttribute("data-freq-hz")).toBe(false);
  });
});
