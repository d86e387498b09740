// "Stage in 3D": the viser view the server runs on its own port (GET /api/viz says which), embedded as an
// iframe, with the two animated controllers and the scenario chosen here (POST /api/viz). The iframe is
// loaded when the panel scrolls into view (a WebGL scene costs CPU the 2D plots would rather have) and unloaded
// when it has been off screen for a while (a connected view keeps the server animating and the page taking its
// frames); the selectors follow changes made in viser's own GUI while the panel is visible.

import { describeError } from "../api";
import type { PresetController, VizRequest, VizState } from "../types";
import { el, uniqueId, setText, setHidden } from "./dom";

export interface Stage3dContext {
  get(signal?: AbortSignal): Promise<VizState>;
  set(request: VizRequest, signal?: AbortSignal): Promise<VizState>;
}

export const DEFAULT_VIZ_CONTROLLERS: [string, string] = ["pi2d", "cglp_pi2d"];
const SYNC_INTERVAL_MS = 3000;
/** Off screen this long, the 3D view is unloaded (scrolling past it briefly keeps it). */
const UNLOAD_AFTER_MS = 5000;

/** Where the viser page is, on this page's host. */
export function vizUrl(port: number, where: Pick<Location, "protocol" | "hostname"> = location): string {
  return `${where.protocol}//${where.hostname}:${port}/`;
}

export class Stage3dPanel {
  readonly container: HTMLElement;
  private readonly left: HTMLSelectElement;
  private readonly right: HTMLSelectElement;
  private readonly scenario: HTMLSelectElement;
  private readonly frameHost: HTMLElement;
  private readonly status: HTMLElement;
  private readonly error: HTMLElement;
  private iframe: HTMLIFrameElement | null = null;
  private port: number | null = null;
  private visible = false;
  private syncTimer: number | null = null;
  private unloadTimer: number | null = null;
  private posting = 0;

  constructor(parent: HTMLElement, controllers: PresetController[], private readonly context: Stage3dContext) {
    const selector = (label: string, attr: string) => {
      const id = uniqueId(`viz-${attr}`);
      const select = el("select", { id, "data-viz": attr, disabled: true },
        ...controllers.map((c) => el("option", { value: c.id }, c.name)));
      return { select, label: el("label", { for: id }, label) };
    };
    const left = selector("left stage", "left");
    const right = selector("right stage", "right");
    this.left = left.select;
    this.right = right.select;
    this.left.value = DEFAULT_VIZ_CONTROLLERS[0];
    this.right.value = DEFAULT_VIZ_CONTROLLERS[1];
    const scenarioId = uniqueId("viz-scenario");
    this.scenario = el("select", { id: scenarioId, "data-viz": "scenario", disabled: true });
    for (const select of [this.left, this.right, this.scenario]) select.addEventListener("change", () => void this.post());
    this.status = el("span", { class: "hint", role: "status", "data-viz-status": "" }, "asking the server…");
    this.error = el("div", { class: "param-error", role: "alert", "data-error-for": "stage3d", hidden: true });
    this.frameHost = el("div", { class: "stage3d-frame" });
    this.container = el("section", { class: "stage3d", "data-panel": "stage3d", "aria-label": "Stage in 3D" },
      el("div", { class: "row-buttons stage3d-controls" }, left.label, this.left, right.label, this.right,
        el("label", { for: scenarioId }, "scenario"), this.scenario, this.status),
      this.error,
      this.frameHost,
      el("p", { class: "hint" }, "The stage of the paper with two controllers side by side (paper-default " +
        "parameters, stage model), the controlled mass moving by the simulated output, magnified. Play, speed and " +
        "magnification are in the 3D view's own panel."));
    parent.append(this.container);
    new IntersectionObserver((entries) => {
      this.visible = entries.some((entry) => entry.isIntersecting);
      if (this.visible) this.ensureFrame();
      else this.scheduleUnload();
      this.scheduleSync();
    }).observe(this.container);
    void this.load();
  }

  private setError(message: string | null): void {
    setHidden(this.error, message === null);
    setText(this.error, message ?? "");
  }

  private async load(): Promise<void> {
    try {
      const state = await this.context.get();
      this.port = state.port;
      if (state.port === null) {
        this.frameHost.replaceChildren(el("div", { class: "stage3d-off", "data-viz-off": "" }, "3D view not running " +
          "(the server was started without it: `resetlab serve` starts it unless --no-viser is given)"));
        setText(this.status, "");
        return;
      }
      this.scenario.replaceChildren(...state.scenarios.map((s) => el("option", { value: s }, s)));
      this.show(state);
      for (const select of [this.left, this.right, this.scenario]) select.disabled = false;
      setText(this.status, "");
      if (this.visible) this.ensureFrame();
      else this.frameHost.replaceChildren(el("div", { class: "stage3d-off" }, "the 3D view loads when you scroll here"));
      this.scheduleSync();
    } catch (error) {
      setText(this.status, "");
      this.setError(`3D view: ${describeError(error)}`);
    }
  }

  /** Mirror the server's state in the selectors (unknown values keep the defaults). */
  private show(state: VizState): void {
    const [a, b] = state.controllers ?? DEFAULT_VIZ_CONTROLLERS;
    const has = (select: HTMLSelectElement, value: string | null) =>
      value !== null && [...select.options].some((o) => o.value === value);
    if (has(this.left, a)) this.left.value = a;
    if (has(this.right, b)) this.right.value = b;
    if (has(this.scenario, state.scenario)) this.scenario.value = state.scenario!;
  }

  private ensureFrame(): void {
    if (this.unloadTimer !== null) {
      clearTimeout(this.unloadTimer);
      this.unloadTimer = null;
    }
    if (this.iframe || this.port === null) return;
    this.iframe = el("iframe", { src: vizUrl(this.port), title: "3D view of the stage (viser)", "data-viz-frame": "",
      allow: "fullscreen" });
    this.frameHost.replaceChildren(this.iframe);
  }

  private scheduleUnload(): void {
    if (this.iframe === null || this.unloadTimer !== null) return;
    this.unloadTimer = window.setTimeout(() => {
      this.unloadTimer = null;
      if (this.visible || this.iframe === null) return;
      this.iframe = null;
      this.frameHost.replaceChildren(el("div", { class: "stage3d-off" },
        "the 3D view was closed while off screen: it loads again when you scroll here"));
    }, UNLOAD_AFTER_MS);
  }

  private async post(): Promise<void> {
    const request: VizRequest = { controllers: [this.left.value, this.right.value], scenario: this.scenario.value };
    this.posting += 1;
    this.setError(null);
    setText(this.status, "simulating for the 3D view…");
    this.container.setAttribute("data-busy", "");
    try {
      const state = await this.context.set(request);
      this.show(state);
      setText(this.status, "");
    } catch (error) {
      setText(this.status, "");
      this.setError(describeError(error));
    } finally {
      this.posting -= 1;
      if (this.posting === 0) this.container.removeAttribute("data-busy");
    }
  }

  /** While visible, follow changes made in viser's own dropdowns. */
  private scheduleSync(): void {
    if (this.syncTimer !== null) {
      clearTimeout(this.syncTimer);
      this.syncTimer = null;
    }
    if (!this.visible || this.port === null) return;
    this.syncTimer = window.setTimeout(async () => {
      this.syncTimer = null;
      if (this.posting === 0 && !this.container.contains(document.activeElement)) {
        try {
          this.show(await this.context.get());
        } catch {
          // the next sync tries again
        }
      }
      this.scheduleSync();
    }, SYNC_INTERVAL_MS);
  }
}
