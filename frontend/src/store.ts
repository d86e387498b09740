// One store holds the design; the API client and the charts subscribe to it. Every change bumps the
// revision, so responses can be matched to the state they were computed from.

import type { DesignState, ParamValue } from "./state";

export type DesignPart = keyof DesignState;

export interface Change {
  revision: number;
  /** True while a slider or handle is being dragged (throttled requests, short time horizons). */
  live: boolean;
  parts: ReadonlySet<DesignPart>;
}

export type Listener = (design: DesignState, change: Change) => void;

export class DesignStore {
  private design: DesignState;
  private revisionCounter = 0;
  /** The last announced change was live: a drag is in progress until commit(). */
  private dragging = false;
  private readonly listeners = new Set<Listener>();
  private readonly grabListeners = new Set<(param: string) => void>();

  constructor(initial: DesignState) {
    this.design = initial;
  }

  get state(): DesignState {
    return this.design;
  }

  get revision(): number {
    return this.revisionCounter;
  }

  subscribe(listener: Listener): () => void {
    this.listeners.add(listener);
    return () => this.listeners.delete(listener);
  }

  /** Listen for grabs of a parameter's slider or handle (see grab). */
  onGrab(listener: (param: string) => void): () => void {
    this.grabListeners.add(listener);
    return () => this.grabListeners.delete(listener);
  }

  /** The slider or handle of `param` was pressed: a drag of it may follow (the charts get ready for one). */
  grab(param: string): void {
    for (const listener of this.grabListeners) listener(param);
  }

  /** Replace some parts of the design. Parts that are deep-equal to the current ones are not reported. */
  update(patch: Partial<DesignState>, options: { live?: boolean } = {}): void {
    const parts = new Set<DesignPart>();
    for (const key of Object.keys(patch) as DesignPart[]) {
      if (JSON.stringify(patch[key]) !== JSON.stringify(this.design[key])) parts.add(key);
    }
    const live = options.live ?? false;
    // A release after a drag carries no new value but must still be announced (full time horizons).
    if (parts.size === 0 && live) return;
    this.design = { ...this.design, ...patch };
    this.revisionCounter += 1;
    this.dragging = live;
    const change: Change = { revision: this.revisionCounter, live, parts };
    for (const listener of this.listeners) listener(this.design, change);
  }

  setParam(name: string, value: ParamValue, options: { live?: boolean } = {}): void {
    this.update({ params: { ...this.design.params, [name]: value } }, options);
  }

  setVisible(id: string, shown: boolean): void {
    this.update({ visible: { ...this.design.visible, [id]: shown } });
  }

  /**
   * Announce the end of a drag: same design, not live, so the full time horizons are requested. Nothing to announce
   * when no drag is in progress (a press without a move, or a second release signal of the same drag).
   */
  commit(): void {
    if (this.dragging) this.update({});
  }
}
