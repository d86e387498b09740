// At most one request in flight per channel; the latest submission wins.
//
// While a slider or handle is being dragged ("live" submissions) a request in flight is allowed to finish
// (the server cannot cancel work it has started, so aborting it would only queue more work behind it) and
// only the newest waiting submission is sent next: older waiting ones are dropped unsent. A committed
// submission (release, numeric entry, toggle) aborts the stale request in flight with its AbortController
// and is sent at once. A response older than one already applied is never applied. When an answer arrives,
// the newest waiting submission is sent before the answer is applied, so drawing overlaps the next request.

import { isAbortError } from "./api";

export interface Submission<Request> {
  request: Request;
  /** Store revision the request was built from; responses are applied in increasing revision only. */
  revision: number;
  /** True while the user is dragging: throttle instead of abort. */
  live: boolean;
}

export interface ChannelHandlers<Request, Response> {
  onResult(response: Response, submission: Submission<Request>): void;
  onError(error: unknown, submission: Submission<Request>): void;
  onBusyChange?(busy: boolean): void;
}

export type RequestRunner<Request, Response> = (request: Request, signal: AbortSignal) => Promise<Response>;

interface InFlight<Request> {
  submission: Submission<Request>;
  abort: AbortController;
}

export class LatestRequestChannel<Request, Response> {
  private inFlight: InFlight<Request> | null = null;
  private waiting: Submission<Request> | null = null;
  private lastAppliedRevision = -Infinity;
  /** Requests aborted because they went stale (for tests and the bench). */
  abortedCount = 0;
  sentCount = 0;

  constructor(
    private readonly run: RequestRunner<Request, Response>,
    private readonly handlers: ChannelHandlers<Request, Response>,
  ) {}

  get busy(): boolean {
    return this.inFlight !== null || this.waiting !== null;
  }

  submit(submission: Submission<Request>): void {
    if (this.inFlight === null) {
      this.start(submission);
      return;
    }
    this.waiting = submission;
    if (!submission.live) {
      this.abortInFlight();
      this.startWaiting();
    }
  }

  /** Abort everything (e.g. the plots this channel feeds were disabled). */
  cancel(): void {
    this.waiting = null;
    this.abortInFlight();
    this.handlers.onBusyChange?.(false);
  }

  private abortInFlight(): void {
    if (this.inFlight !== null) {
      this.inFlight.abort.abort();
      this.inFlight = null;
      this.abortedCount += 1;
    }
  }

  private startWaiting(): void {
    const next = this.waiting;
    this.waiting = null;
    if (next !== null) this.start(next);
  }

  private start(submission: Submission<Request>): void {
    const abort = new AbortController();
    const flight: InFlight<Request> = { submission, abort };
    this.inFlight = flight;
    this.sentCount += 1;
    this.handlers.onBusyChange?.(true);
    this.run(submission.request, abort.signal).then(
      (response) => {
        if (this.inFlight !== flight) return; // aborted or superseded
        this.inFlight = null;
        // The next request goes out before this answer is applied: the server computes it while the
        // browser draws this one (still one request in flight).
        this.startWaiting();
        if (submission.revision > this.lastAppliedRevision) {
          this.lastAppliedRevision = submission.revision;
          this.handlers.onResult(response, submission);
        }
        this.afterFlight();
      },
      (error: unknown) => {
        if (this.inFlight !== flight) return;
        this.inFlight = null;
        this.startWaiting();
        if (!isAbortError(error) && submission.revision > this.lastAppliedRevision) {
          this.lastAppliedRevision = submission.revision;
          this.handlers.onError(error, submission);
        }
        this.afterFlight();
      },
    );
  }

  private afterFlight(): void {
    if (this.inFlight === null && this.waiting !== null) this.startWaiting();
    if (!this.busy) this.handlers.onBusyChange?.(false);
  }
}
