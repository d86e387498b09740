// The shaped reset's trigger in the design: one first-order filter C_s for all reset controllers (each can opt out),
// the reset happening where e_s = C_s·e crosses zero, and an optional minimum time between resets. DOM-free: C_s
// from its kind and corner, its response, the request field, and the URL hash codec.
//
//   lead: C_s(s) = N (s + ω_z) / (s + N ω_z),  N = LEAD_RATIO    lag: C_s(s) = ω_z / (s + ω_z)    (unity DC gain)
//
// the same filters as the server's design helper (core/trigger_design.py), so a proposal is a kind and a corner.

export const TRIGGER_KINDS = ["none", "lead", "lag"] as const;
export type TriggerKind = (typeof TRIGGER_KINDS)[number];

export interface TriggerState {
  kind: TriggerKind;
  /** The corner ω_z / 2π (Hz). */
  cornerHz: number;
  /** No reset within this time of the previous one (s); 0: every zero crossing of e_s resets. */
  minResetIntervalS: number;
  /** Reset controllers that keep the plain reset (at e = 0). */
  exclude: string[];
}

export interface TriggerTf {
  num: number[];
  den: number[];
}

export const LEAD_RATIO = 10;
export const CORNER_RANGE_HZ: readonly [number, number] = [0.01, 10_000];
export const MAX_RESET_INTERVAL_S = 1;

export const DEFAULT_TRIGGER: Readonly<TriggerState> = { kind: "none", cornerHz: 10, minResetIntervalS: 0, exclude: [] };

export const copyTrigger = (trigger: TriggerState): TriggerState => ({ ...trigger, exclude: [...trigger.exclude] });

/** C_s = num/den (descending powers of s) of `kind` with its corner at `cornerHz`; null for none. */
export function triggerTf(kind: TriggerKind, cornerHz: number): TriggerTf | null {
  const w = 2 * Math.PI * cornerHz;
  if (kind === "lead") return { num: [LEAD_RATIO, LEAD_RATIO * w], den: [1, LEAD_RATIO * w] };
  if (kind === "lag") return { num: [w], den: [1, w] };
  return null;
}

/** |C_s| and ∠C_s (degrees) at `freqHz`. */
export function triggerResponse(tf: TriggerTf, freqHz: number): { magnitude: number; phaseDeg: number } {
  const w = 2 * Math.PI * freqHz;
  const poly = (c: number[]) => {
    let re = 0;
    let im = 0;
    for (const a of c) [re, im] = [a - im * w, re * w]; // p·jω + a
    return [re, im] as const;
  };
  const [nr, ni] = poly(tf.num);
  const [dr, di] = poly(tf.den);
  const mag = Math.hypot(nr, ni) / Math.hypot(dr, di);
  return { magnitude: mag, phaseDeg: ((Math.atan2(ni, nr) - Math.atan2(di, dr)) * 180) / Math.PI };
}

/** The controllers of a preset list whose block tree has a reset state (a numeric `reset`). */
export function resetControllerIds(controllers: readonly { id: string; structure: unknown }[]): string[] {
  const hasReset = (node: unknown): boolean => {
    if (node === null || typeof node !== "object") return false;
    if (Array.isArray(node)) return node.some(hasReset);
    const record = node as Record<string, unknown>;
    if (typeof record.reset === "number") return true;
    return Object.values(record).some(hasReset);
  };
  return controllers.filter((controller) => hasReset(controller.structure)).map((controller) => controller.id);
}

/** The `reset_trigger` of controller `id` (null: none), given the reset controllers `resetIds`. */
export function triggerFor(trigger: TriggerState, id: string, resetIds: ReadonlySet<string>): TriggerTf | null {
  if (!resetIds.has(id) || trigger.exclude.includes(id)) return null;
  return triggerTf(trigger.kind, trigger.cornerHz);
}

/** Whether the trigger changes anything the server computes for `id`. */
export const triggered = (trigger: TriggerState, id: string, resetIds: ReadonlySet<string>): boolean =>
  triggerFor(trigger, id, resetIds) !== null;

/** A short description for captions: "lead C_s, corner 12.5 Hz, ≥ 2 ms between resets". */
export function describeTrigger(trigger: TriggerState): string {
  const parts: string[] = [];
  if (trigger.kind !== "none") parts.push(`${trigger.kind} C_s, corner ${Number(trigger.cornerHz.toPrecision(4))} Hz`);
  if (trigger.minResetIntervalS > 0) {
    parts.push(`≥ ${Number((trigger.minResetIntervalS * 1e3).toPrecision(4))} ms between resets (every reset controller)`);
  }
  return parts.length ? parts.join(", ") : "reset at e = 0";
}

/** Why `cornerHz` is not acceptable, or null. */
export function cornerProblem(cornerHz: unknown): string | null {
  if (typeof cornerHz !== "number" || !Number.isFinite(cornerHz)) return "trigger corner must be a number";
  if (cornerHz < CORNER_RANGE_HZ[0] || cornerHz > CORNER_RANGE_HZ[1]) {
    return `trigger corner must be within ${CORNER_RANGE_HZ[0]} Hz to ${CORNER_RANGE_HZ[1]} Hz`;
  }
  return null;
}

export function intervalProblem(intervalS: unknown): string | null {
  if (typeof intervalS !== "number" || !Number.isFinite(intervalS)) return "min reset interval must be a number";
  if (intervalS < 0 || intervalS > MAX_RESET_INTERVAL_S) {
    return `min reset interval must be within 0 s to ${MAX_RESET_INTERVAL_S} s`;
  }
  return null;
}

/** Merge an untrusted trigger (hash, file) onto `base`; each invalid value keeps the base one and adds a problem. */
export function sanitizeTrigger(candidate: unknown, base: TriggerState, controllerIds: readonly string[],
  problems: string[]): TriggerState {
  const trigger = copyTrigger(base);
  if (candidate === undefined) return trigger;
  if (candidate === null || typeof candidate !== "object" || Array.isArray(candidate)) {
    problems.push("trigger is not an object");
    return trigger;
  }
  const given = candidate as Record<string, unknown>;
  if (given.kind !== undefined) {
    if ((TRIGGER_KINDS as readonly unknown[]).includes(given.kind)) trigger.kind = given.kind as TriggerKind;
    else problems.push("trigger kind must be none, lead or lag");
  }
  if (given.cornerHz !== undefined) {
    const problem = cornerProblem(given.cornerHz);
    if (problem) problems.push(problem);
    else trigger.cornerHz = given.cornerHz as number;
  }
  if (given.minResetIntervalS !== undefined) {
    const problem = intervalProblem(given.minResetIntervalS);
    if (problem) problems.push(problem);
    else trigger.minResetIntervalS = given.minResetIntervalS as number;
  }
  if (given.exclude !== undefined) {
    if (Array.isArray(given.exclude) && given.exclude.every((id) => typeof id === "string")) {
      const unknown = given.exclude.filter((id) => !controllerIds.includes(id));
      if (unknown.length) problems.push(`trigger opt-out: unknown controller ${unknown.join(", ")}`);
      trigger.exclude = controllerIds.filter((id) => (given.exclude as string[]).includes(id));
    } else {
      problems.push("trigger opt-out must be a list of controller ids");
    }
  }
  return trigger;
}

/** The hash keys: trig=none|lead|lag, trig_hz, trig_gap_s, trig_off=<ids> (written only when not the default). */
export function encodeTrigger(trigger: TriggerState, query: URLSearchParams): void {
  if (trigger.kind === DEFAULT_TRIGGER.kind && trigger.cornerHz === DEFAULT_TRIGGER.cornerHz &&
      trigger.minResetIntervalS === 0 && trigger.exclude.length === 0) return;
  query.set("trig", trigger.kind);
  query.set("trig_hz", String(trigger.cornerHz));
  if (trigger.minResetIntervalS > 0) query.set("trig_gap_s", String(trigger.minResetIntervalS));
  if (trigger.exclude.length) query.set("trig_off", trigger.exclude.join(","));
}

/** The trigger's keys of a hash as an untrusted candidate for sanitizeTrigger (undefined: none of them). */
export function decodeTrigger(query: URLSearchParams): Record<string, unknown> | undefined {
  const candidate: Record<string, unknown> = {};
  const number = (text: string) => (text.trim() === "" ? Number.NaN : Number(text));
  const kind = query.get("trig");
  if (kind !== null) candidate.kind = kind;
  const corner = query.get("trig_hz");
  if (corner !== null) candidate.cornerHz = number(corner);
  const gap = query.get("trig_gap_s");
  if (gap !== null) candidate.minResetIntervalS = number(gap);
  const off = query.get("trig_off");
  if (off !== null) candidate.exclude = off.split(",").filter((id) => id !== "");
  return Object.keys(candidate).length ? candidate : undefined;
}

/** The reset controllers among the presets (the paper's; main.ts sets them from GET /api/presets at start). */
let resetIds: ReadonlySet<string> = new Set(["picid", "c_iblpf", "c_ibhpf", "c_lpf", "c_hpf", "cglp_pi2d"]);

export function setResetControllers(ids: readonly string[]): void {
  resetIds = new Set(ids);
}

export const resetControllers = (): ReadonlySet<string> => resetIds;
