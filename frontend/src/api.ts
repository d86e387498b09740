// Thin client of the ResetLab REST API (same origin, under /api). Every call takes an AbortSignal so the
// schedulers in scheduler.ts can cancel requests whose answer is no longer wanted.

import { scenarioFieldOf, type ScenarioField } from "./scenariofields";
import type {
  AnalyzeRequest,
  AnalyzeResponse,
  ClosedLoopCheckRequest,
  ClosedLoopCheckResponse,
  DesignCglpRequest,
  DesignCglpResponse,
  DesignTriggerRequest,
  DesignTriggerResponse,
  ExportRequest,
  ExportResponse,
  HealthResponse,
  PresetsResponse,
  StabilityRequest,
  StabilityResponse,
  SimulateRequest,
  SimulateResponse,
  TableRequest,
  TableResponse,
  TuneRequest,
  TuneStarted,
  TuneStatus,
  SweepRequest,
  SweepStarted,
  SweepStatus,
  ValidationIssue,
  VizRequest,
  VizState,
} from "./types";

/** An HTTP error from the API, with the FastAPI validation issues when the body carried them. */
export class ApiError extends Error {
  readonly status: number;
  readonly issues: ValidationIssue[];

  constructor(status: number, issues: ValidationIssue[], message?: string) {
    super(message ?? (issues.map((issue) => issue.msg).join("; ") || `HTTP ${status}`));
    this.name = "ApiError";
    this.status = status;
    this.issues = issues;
  }
}

/** Where an API validation issue belongs in the UI (a scenario issue: its field, or null for the panel). */
export type IssueTarget =
  | { kind: "param"; name: string }
  | { kind: "plant" }
  | { kind: "scenario"; field: ScenarioField | null }
  | { kind: "general" };

/**
 * Map a FastAPI `loc` (e.g. ["body","controllers",7,"params","w_r_rad_s"]) to the control that caused it; `source`,
 * the time plot whose request it was (step, sine, noise), tells which duration a scenario's duration_s is.
 */
export function issueTarget(loc: readonly (string | number)[], source?: string): IssueTarget {
  const paramsAt = loc.indexOf("params");
  if (paramsAt >= 0 && typeof loc[paramsAt + 1] === "string") {
    return { kind: "param", name: loc[paramsAt + 1] as string };
  }
  if (loc.includes("plant")) return { kind: "plant" };
  const field = scenarioFieldOf(loc, source);
  if (loc.includes("scenario") || field !== null) return { kind: "scenario", field };
  return { kind: "general" };
}

/** Turn any error body into validation issues: FastAPI's list form, a plain string detail, or raw text. */
export function parseErrorBody(status: number, bodyText: string): ValidationIssue[] {
  let body: unknown;
  try {
    body = JSON.parse(bodyText);
  } catch {
    return [{ loc: [], msg: bodyText.trim() || `HTTP ${status}` }];
  }
  return issuesOf(status, body, bodyText);
}

function issuesOf(status: number, body: unknown, bodyText: string): ValidationIssue[] {
  const detail = (body as { detail?: unknown } | null)?.detail;
  if (Array.isArray(detail)) {
    return detail.map((item) => {
      const entry = item as Partial<ValidationIssue>;
      return {
        loc: Array.isArray(entry.loc) ? entry.loc : [],
        msg: typeof entry.msg === "string" ? entry.msg : JSON.stringify(item),
        type: typeof entry.type === "string" ? entry.type : undefined,
        ...(entry.ctx && typeof entry.ctx === "object" ? { ctx: entry.ctx } : {}),
      };
    });
  }
  if (typeof detail === "string") return [{ loc: [], msg: detail }];
  return [{ loc: [], msg: `HTTP ${status}: ${bodyText.slice(0, 200)}` }];
}

async function requestJson<T>(path: string, init: RequestInit): Promise<T> {
  const response = await fetch(path, init);
  const text = await response.text();
  if (!response.ok) {
    throw new ApiError(response.status, parseErrorBody(response.status, text));
  }
  return JSON.parse(text) as T;
}

function postJson<T>(path: string, body: unknown, signal?: AbortSignal): Promise<T> {
  return requestJson<T>(path, {
    method: "POST",
    headers: { "Content-Type": "application/json" },
    body: JSON.stringify(body),
    signal,
  });
}

/** The API root, relative to the page so the app also works when served under a sub-path. */
const API_ROOT = "api";

type LivePath = "analyze" | "simulate";
interface LiveReply {
  id: number | null;
  status: number;
  server_ms?: number;
  body?: unknown;
  detail?: unknown;
}

/** What LiveSocket needs of a socket (a WebSocket; tests pass a fake). */
export type SocketLike = Pick<WebSocket, "readyState" | "send" | "onopen" | "onmessage" | "onclose">;

const openSocket = (url: string): SocketLike => new WebSocket(url);

/**
 * POST /api/analyze and /api/simulate over the server's /api/live WebSocket while it is open, over HTTP
 * otherwise: same bodies, answers and 422 details. During a drag the browser then handles an answer as one task
 * instead of several (headers, body, promises), each of which would wait behind a frame. A request whose
 * socket closes before the answer is sent again over HTTP; an aborted one is forgotten (its answer ignored).
 * `onAnswer` hears of every answer: the server's time and the round trip (for the latency bench).
 */
export class LiveSocket {
  private socket: SocketLike | null = null;
  private readonly pending = new Map<number, { path: LivePath; body: unknown; signal?: AbortSignal;
    started: number; resolve(value: unknown): void; reject(error: unknown): void }>();
  private nextId = 1;
  private retryAt = 0;
  private retryMs: number;
  onAnswer: ((answer: { path: LivePath; serverMs: number; roundTripMs: number }) => void) | null = null;

  constructor(private readonly url: () => string, private readonly open: (url: string) => SocketLike = openSocket,
    private readonly firstRetryMs = 1000, private readonly maxRetryMs = 60_000) {
    this.retryMs = firstRetryMs;
  }

  /**
   * Open the socket unless it is open or opening, or the page has no WebSocket (then everything goes over HTTP);
   * after a failure wait 1, 2, 4 … 60 s before trying again.
   */
  connect(): void {
    if (this.socket !== null || typeof WebSocket === "undefined" || performance.now() < this.retryAt) return;
    const socket = this.open(this.url());
    this.socket = socket;
    socket.onopen = () => {
      this.retryMs = this.firstRetryMs;
    };
    socket.onmessage = (event) => this.onReply(JSON.parse(String(event.data)) as LiveReply);
    socket.onclose = () => {
      if (this.socket !== socket) return;
      this.socket = null;
      this.retryAt = performance.now() + this.retryMs;
      this.retryMs = Math.min(2 * this.retryMs, this.maxRetryMs);
      for (const [id, entry] of this.pending) { // nothing is lost: unanswered requests go over HTTP
        this.pending.delete(id);
        postJson(`${API_ROOT}/${entry.path}`, entry.body, entry.signal).then(entry.resolve, entry.reject);
      }
    };
  }

  /** POST api/<path>: over the socket when it is open and `small` (see LIVE_MAX_VALUES), else over HTTP. */
  post<T>(path: LivePath, body: unknown, signal?: AbortSignal, small = true): Promise<T> {
    this.connect();
    const socket = this.socket;
    if (!small || socket === null || socket.readyState !== WebSocket.OPEN || signal?.aborted) {
      return postJson<T>(`${API_ROOT}/${path}`, body, signal);
    }
    const id = this.nextId++;
    return new Promise<T>((resolve, reject) => {
      this.pending.set(id, { path, body, signal, started: performance.now(), resolve: resolve as (v: unknown) => void,
        reject });
      signal?.addEventListener("abort", () => {
        if (this.pending.delete(id)) reject(new DOMException("The request was aborted.", "AbortError"));
      }, { once: true });
      socket.send(JSON.stringify({ id, path, body }));
    });
  }

  private onReply(reply: LiveReply): void {
    const entry = reply.id === null ? undefined : this.pending.get(reply.id);
    if (!entry) return; // aborted, or a refusal of the message itself (which this client never sends)
    this.pending.delete(reply.id!);
    this.onAnswer?.({ path: entry.path, serverMs: reply.server_ms ?? NaN, roundTripMs: performance.now() - entry.started });
    if (reply.status === 200) entry.resolve(reply.body);
    else entry.reject(new ApiError(reply.status, issuesOf(reply.status, reply, JSON.stringify(reply))));
  }
}

/**
 * Answers that go over the socket: at most this many controller × frequency (analyze) or controller × sample
 * (simulate) values. Chromium takes a WebSocket message in through a small buffer it refills step by step, each
 * step a task on a busy machine, so large answers arrive sooner over HTTP.
 */
export const LIVE_MAX_VALUES = { analyze: 4 * 320, simulate: 8 * 500 };

export const live = new LiveSocket(() => {
  const url = new URL(`${API_ROOT}/live`, location.href);
  url.protocol = url.protocol === "https:" ? "wss:" : "ws:";
  return url.href;
});

export const api = {
  health: (signal?: AbortSignal) => requestJson<HealthResponse>(`${API_ROOT}/health`, { signal }),
  presets: (signal?: AbortSignal) => requestJson<PresetsResponse>(`${API_ROOT}/presets`, { signal }),
  analyze: (request: AnalyzeRequest, signal?: AbortSignal) => live.post<AnalyzeResponse>("analyze", request, signal,
    request.controllers.length * request.grid.points <= LIVE_MAX_VALUES.analyze),
  simulate: (request: SimulateRequest, signal?: AbortSignal) => live.post<SimulateResponse>("simulate", request, signal,
    request.controllers.length * request.max_points <= LIVE_MAX_VALUES.simulate),
  table: (request: TableRequest, signal?: AbortSignal) =>
    postJson<TableResponse>(`${API_ROOT}/table`, request, signal),
  closedLoopCheck: (request: ClosedLoopCheckRequest, signal?: AbortSignal) =>
    postJson<ClosedLoopCheckResponse>(`${API_ROOT}/closed_loop_check`, request, signal),
  designCglp: (request: DesignCglpRequest, signal?: AbortSignal) =>
    postJson<DesignCglpResponse>(`${API_ROOT}/design/cglp`, request, signal),
  designTrigger: (request: DesignTriggerRequest, signal?: AbortSignal) =>
    postJson<DesignTriggerResponse>(`${API_ROOT}/design/trigger`, request, signal),
  stability: (request: StabilityRequest, signal?: AbortSignal) =>
    postJson<StabilityResponse>(`${API_ROOT}/stability`, request, signal),
  /** Start a tuning job (202); a 429 means the server already runs its maximum number of jobs. */
  tune: (request: TuneRequest, signal?: AbortSignal) => postJson<TuneStarted>(`${API_ROOT}/tune`, request, signal),
  tuneStatus: (jobId: string, signal?: AbortSignal) =>
    requestJson<TuneStatus>(`${API_ROOT}/tune/${encodeURIComponent(jobId)}`, { signal }),
  exportController: (request: ExportRequest, signal?: AbortSignal) =>
    postJson<ExportResponse>(`${API_ROOT}/export`, request, signal),
  viz: (signal?: AbortSignal) => requestJson<VizState>(`${API_ROOT}/viz`, { signal }),
  setViz: (request: VizRequest, signal?: AbortSignal) => postJson<VizState>(`${API_ROOT}/viz`, request, signal),
  /** Start a sweep job (202); a 429 while the server runs its maximum number of sweeps. */
  sweep: (request: SweepRequest, signal?: AbortSignal) => postJson<SweepStarted>(`${API_ROOT}/sweep`, request, signal),
  sweepStatus: (jobId: string, signal?: AbortSignal) =>
    requestJson<SweepStatus>(`${API_ROOT}/sweep/${encodeURIComponent(jobId)}`, { signal }),
  /** Cancel a sweep job: answers its state once stopped (the cells computed so far). */
  cancelSweep: (jobId: string) =>
    requestJson<SweepStatus>(`${API_ROOT}/sweep/${encodeURIComponent(jobId)}`, { method: "DELETE" }),
};

export function isAbortError(error: unknown): boolean {
  return error instanceof DOMException && error.name === "AbortError";
}

/** The message for a request that never reached the server (fetch rejects with a TypeError). */
export const unreachable = (detail: string): string => `cannot reach the ResetLab server (${detail})`;

/** Any failure as validation issues: the API's own, or one general issue (shown next to the control or in the banner). */
export function errorIssues(error: unknown): ValidationIssue[] {
  if (error instanceof ApiError) return error.issues.length ? error.issues : [{ loc: [], msg: error.message }];
  return [{ loc: [], msg: error instanceof TypeError ? unreachable(error.message) : String(error) }];
}

/** A failure in one line: the issues' messages. */
export function issueText(error: unknown): string {
  if (error instanceof ApiError) return error.issues.map((issue) => issue.msg).join("; ") || error.message;
  return error instanceof TypeError ? unreachable(error.message) : String(error);
}

/** A failure in one line for a tool's error field: each issue with where it is, and the HTTP status unless 422. */
export function describeError(error: unknown): string {
  if (error instanceof ApiError) {
    const where = (loc: (string | number)[]) => loc.filter((part) => part !== "body").join(".");
    const text = error.issues.map((issue) => (where(issue.loc) ? `${where(issue.loc)}: ${issue.msg}` : issue.msg))
      .join("; ") || error.message;
    return error.status === 422 ? text : `${text} (HTTP ${error.status})`;
  }
  if (error instanceof TypeError) return unreachable(error.message);
  return error instanceof Error ? error.message : String(error);
}
