// The busy indicator (#busy, data-busy) and the plots' busy marks: what is being computed right now.

import type { ChannelName } from "../session/session";
import { TIME_CHANNELS, type TimeChannelName } from "../session/requests";
import { setText } from "./dom";

/** One-off requests the user starts (not channels): shown in the busy indicator too. */
export type TaskName = "check" | "design" | "stability" | "tune" | "export" | "trigger" | "sweep";

const LABELS: Record<ChannelName | TaskName, string> = { analyze: "frequency", step: "step", sine: "sine",
  noise: "noise", check: "closed-loop check", design: "design helper", stability: "stability", tune: "tuning",
  export: "export", trigger: "trigger design", sweep: "design map" };

interface Markable {
  setBusy(busy: boolean): void;
}

export class BusyIndicator {
  private readonly channels = new Set<ChannelName>();
  private readonly tasks = new Set<TaskName>();
  /** The channels marked busy on screen: `channels`, and while dragging those that were busy in the drag. */
  private shown = new Set<ChannelName>();

  constructor(private readonly element: HTMLElement, private readonly frequencyCharts: Markable[],
    private readonly timeCharts: (name: TimeChannelName) => Markable, private readonly dragging: () => boolean) {}

  channel(name: ChannelName, busy: boolean): void {
    if (busy) this.channels.add(name);
    else this.channels.delete(name);
    this.show();
  }

  task(name: TaskName, busy: boolean): void {
    if (busy) this.tasks.add(name);
    else this.tasks.delete(name);
    this.show();
  }

  /** Mark what is computing. At the end of a drag, only what is still computing stays marked. */
  show(): void {
    // While dragging, a plot stays marked busy from its first request to the release: each step's request follows
    // the last answer within a frame or two, and the marks would flicker at the drag's rate.
    if (this.dragging()) this.shown = new Set([...this.shown, ...this.channels]);
    else this.shown = new Set(this.channels);
    for (const chart of this.frequencyCharts) chart.setBusy(this.shown.has("analyze"));
    for (const name of TIME_CHANNELS) this.timeCharts(name).setBusy(this.shown.has(name));
    const active = [...this.shown, ...this.tasks].map((name) => LABELS[name]);
    setText(this.element, active.length ? `computing: ${active.join(", ")}…` : "idle");
    this.element.toggleAttribute("data-busy", active.length > 0);
  }
}
