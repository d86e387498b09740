// Draggable handles on the Bode magnitude plot (like MATLAB's Control System Designer): each sits at a corner
// frequency on the loop magnitude of the controller it shapes and moves that parameter when dragged
// horizontally (Shift held: ten times slower, from where Shift was pressed). Keyboard: focus a handle, ←/→ move it by
// 1/100 decade, PageUp/PageDown by 1/10 decade, Shift a tenth of either (as the sliders do). A handle whose
// frequency lies off the plot stays at the plot's edge (marked data-at-edge), where it can be grabbed; dragged past
// the edge it stays there, with the parameter at the edge's frequency.

import uPlot from "uplot";
import { controllerStyle } from "../controllers";
import { displayToFreqHz, formatNumber, freqHzToDisplay, unitLabel } from "../numeric";
import { FINE_FACTOR, keyPositions, POSITIONS_PER_DECADE } from "../slider";
import type { DesignSpec, DesignState } from "../state";
import type { DesignStore } from "../store";
import type { LineChart } from "./charts";
import { el, setAttr, setHidden } from "./dom";
import "./controls.css";
import { hideSyncedCursor } from "./uplot-private";

export interface HandleSpec {
  param: string;
  label: string;
  /** Controller whose curve the handle sits on (the first visible of these). */
  controllers: string[];
  /** A handle of something other than a parameter (the reset trigger's corner): its frequency in rad/s (null:
   * hidden), the controllers it sits on, and how a move sets it. */
  custom?: {
    value(design: DesignState): number | null;
    controllers(design: DesignState): string[];
    set(wRadS: number, live: boolean): void;
  };
}

export const BODE_HANDLES: readonly HandleSpec[] = [
  { param: "w_i_rad_s", label: "ω_i", controllers: ["pid", "pi2d", "cglp_pi2d"] },
  { param: "w_i2_rad_s", label: "ω_I2", controllers: ["pi2d", "picid", "cglp_pi2d"] },
  { param: "w_r_rad_s", label: "ω_r", controllers: ["cglp_pi2d"] },
  { param: "w_b_rad_s", label: "ω_b", controllers: ["c_iblpf", "c_ibhpf", "c_lpf", "c_hpf"] },
];

const RAD_PER_HZ = 2 * Math.PI;

interface HandleElement {
  spec: HandleSpec;
  knob: HTMLElement;
  line: HTMLElement;
}

export class BodeHandles {
  private handles: HandleElement[] = [];
  private plot: uPlot | null = null;
  private dragging: HandleElement | null = null;
  private overRect: DOMRect | null = null;
  /** While Shift is held in a drag: where the pointer and the value were when it was pressed. */
  private fineAnchor: { xPx: number; wRadS: number } | null = null;

  constructor(
    private readonly chart: LineChart,
    private readonly store: DesignStore,
    private readonly spec: DesignSpec,
    private readonly extra: readonly HandleSpec[] = [],
  ) {
    chart.onBuild = (u) => this.attach(u);
    chart.drawHooks.push(() => this.position());
  }

  private attach(u: uPlot): void {
    this.plot = u;
    const specs = [...BODE_HANDLES.filter((handle) => handle.param in this.spec.params), ...this.extra];
    this.handles = specs.map((handle) => {
      const line = el("div", { class: "bode-handle-line", "aria-hidden": "true" });
      const knob = el("div", {
        class: "bode-handle", role: "slider", tabindex: 0, "data-handle": handle.param,
        "aria-label": `${handle.label} handle on the Bode magnitude plot`,
      }, handle.label);
      this.bind(knob, handle);
      u.over.append(line, knob);
      return { spec: handle, knob, line };
    });
    this.position();
  }

  private bind(knob: HTMLElement, handle: HandleSpec): void {
    const entry = () => this.handles.find((h) => h.spec === handle)!;
    knob.addEventListener("pointerdown", (event) => {
      event.preventDefault();
      event.stopPropagation();
      // The handle takes the focus (arrow keys then move it), as a slider does when grabbed. Left in a numeric
      // entry, the focus would make every drag step rewrite a focused text field (a caret update and a layout).
      knob.focus({ preventScroll: true });
      knob.setPointerCapture(event.pointerId);
      // Hide the (synced) cursor: it would stay where the pointer crossed the plot on its way to the handle, and
      // every redraw of the drag would update it and the legends of all five frequency plots.
      if (this.plot) hideSyncedCursor(this.plot);
      this.dragging = entry();
      // the plot does not move during a drag: measuring it once spares a forced layout per pointer move
      this.overRect = this.plot?.over.getBoundingClientRect() ?? null;
      knob.classList.add("dragging");
      this.store.grab(handle.param);
    });
    // Keep uPlot from starting a zoom, and from moving its (synced) cursor and legends on every drag step.
    for (const type of ["mousedown", "mousemove", "mouseup"] as const) {
      knob.addEventListener(type, (event) => event.stopPropagation());
    }
    knob.addEventListener("pointermove", (event) => {
      if (this.dragging?.spec !== handle || !this.plot || !this.overRect) return;
      const rect = this.overRect;
      const xPx = Math.min(Math.max(event.clientX - rect.left, 0), rect.width);
      const units = this.store.state.units;
      const wAt = (px: number) => displayToFreqHz(this.plot!.posToVal(px, "x"), units) * RAD_PER_HZ;
      if (!event.shiftKey) {
        this.fineAnchor = null;
        this.setFrequency(handle, wAt(xPx), true); // under the pointer (at the edge: the edge's frequency)
        return;
      }
      this.fineAnchor ??= { xPx, wRadS: valueOf(handle, this.store.state) ?? wAt(xPx) };
      const anchor = this.fineAnchor;
      this.setFrequency(handle, anchor.wRadS * Math.pow(wAt(xPx) / wAt(anchor.xPx), 1 / FINE_FACTOR), true);
    });
    const release = (event: PointerEvent) => {
      if (this.dragging?.spec !== handle) return;
      this.dragging = null;
      this.fineAnchor = null;
      knob.classList.remove("dragging");
      if (knob.hasPointerCapture(event.pointerId)) knob.releasePointerCapture(event.pointerId);
      this.store.commit();
    };
    knob.addEventListener("pointerup", release);
    knob.addEventListener("pointercancel", release);
    knob.addEventListener("keydown", (event) => {
      const positions = keyPositions(event.key, event.shiftKey);
      if (positions === null) return;
      event.preventDefault();
      const decades = positions / POSITIONS_PER_DECADE;
      const current = valueOf(handle, this.store.state);
      if (current !== null) this.setFrequency(handle, current * Math.pow(10, decades), false);
    });
  }

  private setFrequency(handle: HandleSpec, wRadS: number, live: boolean): void {
    if (handle.custom) {
      handle.custom.set(wRadS, live);
      this.position();
      return;
    }
    const paramSpec = this.spec.params[handle.param];
    const clamped = Math.min(Math.max(wRadS, paramSpec.min ?? wRadS), paramSpec.max ?? wRadS);
    this.store.setParam(handle.param, Number(clamped.toPrecision(6)), { live });
    this.position();
  }

  /** Put every handle at its parameter's frequency, on the loop magnitude of its controller. */
  position(design: DesignState = this.store.state): void {
    const u = this.plot;
    if (!u || u.scales.x.min === undefined) return;
    // The plotting area in CSS pixels from uPlot's own geometry: reading the overlay's size here, in a draw
    // hook after DOM writes, would force a synchronous layout on every redraw of a drag.
    const widthPx = u.bbox.width / uPlot.pxRatio;
    const heightPx = u.bbox.height / uPlot.pxRatio;
    for (const { spec, knob, line } of this.handles) {
      const wRadS = valueOf(spec, design);
      if (spec.custom) {
        setHidden(knob, wRadS === null);
        setHidden(line, wRadS === null);
      }
      if (wRadS === null) continue;
      const xValue = freqHzToDisplay(wRadS / RAD_PER_HZ, design.units);
      const exactPx = u.valToPos(xValue, "x");
      const inside = exactPx >= 0 && exactPx <= widthPx;
      const xPx = Math.min(Math.max(exactPx, 0), widthPx);
      const edgeValue = inside ? xValue : u.posToVal(xPx, "x");
      const owner = (spec.custom?.controllers(design) ?? spec.controllers).find((id) => design.visible[id]);
      const magnitudeDb = owner ? this.chart.valueAt(owner, edgeValue) : null;
      const yPx = magnitudeDb === null ? 14 : Math.min(Math.max(u.valToPos(magnitudeDb, "y"), 8), heightPx - 8);
      if (inside) knob.removeAttribute("data-at-edge");
      else setAttr(knob, "data-at-edge", exactPx < 0 ? "left" : "right");
      // transforms, not left/top: moving a handle then needs no layout
      knob.style.transform = `translate(${xPx}px, ${yPx}px) translate(-50%, -50%)`;
      line.style.transform = `translateX(${xPx}px)`;
      const colour = owner ? controllerStyle(owner).colour : "#666";
      knob.style.borderColor = colour;
      line.style.borderColor = colour;
      const shown = `${formatNumber(xValue, 4)} ${unitLabel(design.units)}`;
      setAttr(knob, "aria-valuenow", String(wRadS));
      setAttr(knob, "aria-valuetext", `${spec.label} = ${shown}`);
      setAttr(knob, "title", `${spec.label} = ${shown} (${spec.param}); ` +
        (inside ? "drag horizontally" : "off the plot: pinned at its edge, drag it back in"));
    }
  }
}

/** The handle's frequency (rad/s) in `design`, null when it has none (a custom handle switched off). */
function valueOf(handle: HandleSpec, design: DesignState): number | null {
  if (handle.custom) return handle.custom.value(design);
  const value = design.params[handle.param];
  return typeof value === "number" ? value : null;
}
