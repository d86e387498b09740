// The URL hash follows the committed design: every committed change (a drag's release, a typed value, a toggle, a
// plant or scenario change) pushes a history entry, so Back/Forward and Ctrl+Z / Ctrl+Shift+Z (Ctrl+Y) move
// through the designs. The first write of a page replaces its entry; a hash the user edits or pastes, and an
// entry Back/Forward returns to, are read back into the design.

import { decodeDesign, encodeDesign } from "../hash";
import type { DesignSpec, DesignState } from "../state";

/** What HashSync needs of window.history and window.location (tests pass fakes). */
export interface HistoryLike {
  readonly state: unknown;
  pushState(data: unknown, unused: string, url: string): void;
  replaceState(data: unknown, unused: string, url: string): void;
  back(): void;
  forward(): void;
}

/** The app's mark in history.state: the entry's position among the app's entries of this tab. */
interface EntryState {
  resetlabIndex: number;
}

const indexOf = (state: unknown): number | null => {
  const index = (state as Partial<EntryState> | null)?.resetlabIndex;
  return typeof index === "number" && Number.isInteger(index) && index >= 0 ? index : null;
};

/** Whether a key press belongs to a text field, where the browser's own undo applies. */
export function isTextEntry(target: EventTarget | null): boolean {
  const element = target as (HTMLElement & { type?: string }) | null;
  if (!element || typeof element.tagName !== "string") return false;
  const tag = element.tagName.toLowerCase();
  if (tag === "textarea" || element.isContentEditable) return true;
  if (tag !== "input") return false;
  return !["range", "checkbox", "radio", "button", "submit", "reset", "file", "color"].includes(element.type ?? "");
}

/** Ctrl/⌘+Z: undo; Ctrl/⌘+Shift+Z or Ctrl+Y: redo; anything else: null. */
export function undoKey(event: Pick<KeyboardEvent, "key" | "ctrlKey" | "metaKey" | "shiftKey" | "altKey">):
  "undo" | "redo" | null {
  if (!(event.ctrlKey || event.metaKey) || event.altKey) return null;
  const key = event.key.toLowerCase();
  if (key === "z") return event.shiftKey ? "redo" : "undo";
  if (key === "y" && !event.shiftKey) return "redo";
  return null;
}

export class HashSync {
  private written = "";
  /** Position of the current entry among the app's entries (0: the entry the page was opened with). */
  private index = 0;
  /** While a hash from outside the app is applied, the write it causes replaces the entry instead of pushing. */
  private restoring = false;
  private first = true;

  constructor(private readonly defaults: DesignState, private readonly spec: DesignSpec,
    private readonly history: HistoryLike = window.history,
    private readonly location: { readonly hash: string } = window.location) {
    this.index = indexOf(history.state) ?? 0;
  }

  /** The design the page's hash describes, with what in it was ignored. */
  read(): { design: DesignState; problems: string[] } {
    return decodeDesign(this.location.hash, this.defaults, this.spec);
  }

  /** Show `design` in the hash: a new history entry for a committed change, the same entry otherwise. */
  write(design: DesignState): void {
    const hash = encodeDesign(design);
    if (hash === this.written) return;
    this.written = hash;
    if (this.first || this.restoring) {
      this.first = false;
      this.history.replaceState({ resetlabIndex: this.index } satisfies EntryState, "", hash);
      return;
    }
    this.index += 1;
    this.history.pushState({ resetlabIndex: this.index } satisfies EntryState, "", hash);
  }

  /** Whether there is an earlier design of this app to go back to. */
  get canUndo(): boolean {
    return this.index > 0;
  }

  undo(): void {
    if (this.canUndo) this.history.back();
  }

  redo(): void {
    this.history.forward();
  }

  /** The entry became current (Back/Forward, an edited hash): `apply` its design when it is not the one shown. */
  restore(apply: (decoded: { design: DesignState; problems: string[] }) => void): void {
    // an entry without the app's mark is one the browser made for a hash edited in the address bar
    const marked = indexOf(this.history.state);
    this.index = marked ?? this.index + 1;
    if (marked === null) this.history.replaceState({ resetlabIndex: this.index } satisfies EntryState, "", this.location.hash);
    if (this.location.hash === this.written) return;
    this.written = this.location.hash;
    this.restoring = true;
    try {
      apply(this.read());
    } finally {
      this.restoring = false;
    }
  }

  /** Call `apply` with the design of a hash changed from outside the app; Ctrl+Z / Ctrl+Shift+Z move in history. */
  listen(apply: (decoded: { design: DesignState; problems: string[] }) => void): void {
    const onNavigate = () => this.restore(apply);
    window.addEventListener("popstate", onNavigate);
    window.addEventListener("hashchange", onNavigate);
    window.addEventListener("keydown", (event) => {
      const action = undoKey(event);
      if (!action || isTextEntry(event.target)) return;
      event.preventDefault();
      if (action === "undo") this.undo();
      else this.redo();
    });
  }
}
