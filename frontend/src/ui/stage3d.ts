// "Stage in 3D": the viser view the server runs on its own port (GET /api/viz says which), embedded as an
// iframe, with the two animated controllers and the scenario chosen here (POST /api/viz), simulated with the design
// on screen (its parameters and plant): sent when the panel is in view and the design differs from the one the view
// animates, after committed changes only (not during a drag), one request at a time. The iframe is
// loaded when the panel scrolls into view (a WebGL scene costs CPU the 2D plots would rather have) and unloaded
// when it has been off screen for a while (a connected view keeps the server animating and the page taking its
// frames); the selectors follow changes made in viser's own GUI while the panel is visible.

import { describeError } from "../api";
import type { PresetController, VizRequest, VizState } from "../types";
import { el, uniqueId, setAttr, setText, setHidden } from "./dom";

export interface Stage3dContext {
  get(signal?: AbortSignal): Promise<VizState>;
  set(request: VizRequest, signal?: AbortSignal): Promise<VizState>;
  /** The request for the design on screen with these controllers and scenario. */
  request(controllers: [string, string], scenario: string): VizRequest;
  /** Why the view cannot animate the design on screen (a measured FRF has no time-domain model), or null. */
  unavailable(): string | null;
  /** Call `listener` after each committed change of the design (not during a drag). */
  onDesign(listener: () => void): void;
}

/** What the 3D view shows, in words: which controller on which side, and whose parameters on which plant. */
export function vizCaption(state: VizState, current: boolean): string {
  const [left, right] = state.names ?? state.controllers ?? ["—", "—"];
  const whose = state.params === undefined || state.params === null
    ? "with the paper's default parameters"
    : current ? "with the design on screen (its parameters)" : "with an earlier design (it updates when in view)";
  return `Left: ${left}, right: ${right}, ${whose} on ${state.plant ?? "the stage model"}: the controlled mass moves ` +
    "by the simulated output, magnified. Play, speed and magnification are in the 3D view's own panel.";
}

/** Why there is no 3D view to show (the server runs without it, or it could not start), in words. */
export function vizOffText(state: Pick<VizState, "status" | "error">): string {
  return state.status === "failed" ? `3D view not running: ${state.error ?? "it could not start"}`
    : "3D view not running (the server was started without it: `resetlab serve` starts it unless --no-viser is given)";
}

export const DEFAULT_VIZ_CONTROLLERS: [string, string] = ["pi2d", "cglp_pi2d"];
/** While the server starts the view (seconds after it answers), how often to ask whether it runs. */
const STARTING_POLL_MS = 500;
const SYNC_INTERVAL_MS = 3000;
/** Off screen this long, the 3D view is unloaded (scrolling past it briefly keeps it). */
const UNLOAD_AFTER_MS = 5000;

const designPart = (request: VizRequest): string => JSON.stringify([request.plant ?? null, request.params ?? null]);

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
  private readonly caption: HTMLElement;
  /** The plant and parameters (JSON) the view animates, as far as this page knows. */
  private shown: string | null = null;
  private state: VizState | null = null;
  private pending = false;
  private sent: Pick<VizRequest, "plant" | "params"> | null = null;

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
    this.caption = el("p", { class: "hint", "data-viz-caption": "" });
    this.status = el("span", { class: "hint", role: "status", "data-viz-status": "" }, "asking the server…");
    this.error = el("div", { class: "param-error", role: "alert", "data-error-for": "stage3d", hidden: true });
    this.frameHost = el("div", { class: "stage3d-frame" });
    this.container = el("section", { class: "stage3d", "data-panel": "stage3d", "aria-label": "Stage in 3D" },
      el("div", { class: "row-buttons stage3d-controls" }, left.label, this.left, right.label, this.right,
        el("label", { for: scenarioId }, "scenario"), this.scenario, this.status),
      this.error,
      this.frameHost,
      this.caption);
    parent.append(this.container);
    new IntersectionObserver((entries) => {
      this.visible = entries.some((entry) => entry.isIntersecting);
      if (this.visible) {
        this.ensureFrame();
        this.follow();
      } else this.scheduleUnload();
      this.scheduleSync();
    }).observe(this.container);
    context.onDesign(() => this.follow());
    void this.load();
  }

  /** In view, send the design on screen when the view animates another one (at most one request at a time). */
  private follow(): void {
    if (!this.visible || this.port === null || !this.state) return;
    this.markCurrent();
    if (this.context.unavailable() || this.shown === this.requestKey()) return;
    if (this.posting > 0) this.pending = true;
    else void this.post();
  }

  /** The design part (plant, parameters) of the request for the design on screen. */
  private requestKey(): string {
    return designPart(this.context.request([this.left.value, this.right.value], this.scenario.value));
  }

  /** data-viz-design: "current" when the view animates the design on screen, else "stale" or "unavailable". */
  private markCurrent(): void {
    const reason = this.context.unavailable();
    const current = this.shown !== null && this.shown === this.requestKey();
    setAttr(this.container, "data-viz-design", reason ? "unavailable" : current ? "current" : "stale");
    if (this.state) {
      setText(this.caption, vizCaption(this.state, current) +
        (reason ? ` It keeps the last design it was sent: ${reason}.` : ""));
    }
  }

  private setError(message: string | null): void {
    setHidden(this.error, message === null);
    setText(this.error, message ?? "");
  }

  private async load(): Promise<void> {
    try {
      const state = await this.context.get();
      if (state.status === "starting") {
        setText(this.status, "the 3D view is starting…");
        window.setTimeout(() => void this.load(), STARTING_POLL_MS);
        return;
      }
      this.port = state.port;
      if (state.port === null) {
        this.frameHost.replaceChildren(el("div", { class: "stage3d-off", "data-viz-off": "" }, vizOffText(state)));
        setText(this.status, "");
        return;
      }
      this.scenario.replaceChildren(...state.scenarios.map((s) => el("option", { value: s }, s)));
      this.show(state);
      this.follow();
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
    this.state = state;
    this.markCurrent();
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
    const reason = this.context.unavailable();
    const controllers: [string, string] = [this.left.value, this.right.value];
    const request: VizRequest = reason ? { controllers, scenario: this.scenario.value, ...this.lastDesign() }
      : this.context.request(controllers, this.scenario.value);
    this.posting += 1;
    this.setError(null);
    setText(this.status, "simulating for the 3D view…");
    this.container.setAttribute("data-busy", "");
    try {
      const state = await this.context.set(request);
      if (!reason) this.shown = designPart(request);
      this.sent = { plant: request.plant, params: request.params };
      this.show(state);
      setText(this.status, "");
    } catch (error) {
      setText(this.status, "");
      this.setError(describeError(error));
    } finally {
      this.posting -= 1;
      if (this.posting === 0) this.container.removeAttribute("data-busy");
      if (this.posting === 0 && this.pending) {
        this.pending = false;
        this.follow();
      }
    }
  }

  /** The plant and parameters last sent (a selector change keeps them while the design cannot be sent). */
  private lastDesign(): Pick<VizRequest, "plant" | "params"> {
    return this.sent ?? { params: this.state?.params ?? null };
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
