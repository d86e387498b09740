// The frequency and time plots' requests: one latest-wins channel per plot family, the caches that spare the
// server work during a drag, and the drag's scheduling. No DOM: answers go to a SessionView.

import { errorIssues, type api } from "../api";
import { DependencyMap, mergeAnalysis } from "../dependency";
import { LruCache } from "../memo";
import { LatestRequestChannel, type Submission } from "../scheduler";
import { controllerFingerprint, hashString } from "../simcache";
import { plantSupportsTimeDomain, type DesignState } from "../state";
import type { Change } from "../store";
import type {
  AnalyzeRequest, AnalyzeResponse, Margins, SimulateRequest, SimulateResponse, SimulationResult, ValidationIssue,
} from "../types";
import {
  analyzeRequest, maxTimePoints, measurementRequest, PLOT_SIGNALS, SAMPLE_RATE_HZ, scenarioRequest, simulateRequest,
  TIME_CHANNELS, type TimeChannelName,
} from "./requests";
import { StabilityTests, type StabilityOutput } from "./stability";
import { ClosedLoopSweeps, type SweepOutput } from "./sweeps";

export type ChannelName = "analyze" | TimeChannelName;

/** What the margins table shows for a controller no full answer has described yet. */
const NO_MARGINS: Margins = { crossovers: [], gain_margins: [], peak_sensitivity_db: null, peak_sensitivity_freq_hz: null,
  phase_margin_deg: null };
/** While dragging, time plots are asked for at most this often, so the frequency plots keep the server. */
export const LIVE_TIME_INTERVAL_MS = 100;
/** Simulated while dragging; the noise spectrum needs a long record and follows on release. */
export const LIVE_TIME_CHANNELS = ["step", "sine"] as const;

/** An analysis of the full design; during a drag `body` may ask only for the controllers that change. */
export interface AnalyzeJob {
  full: AnalyzeRequest;
  body: AnalyzeRequest;
  /** The full answer the partial one is merged into (null when `body` is `full`). */
  base: AnalyzeResponse | null;
}

/** A simulation request for the controllers missing from the cache, with every controller's cache key. */
export interface TimeJob {
  body: SimulateRequest;
  /** Cache keys of all controllers, in the order of the analysis. */
  keys: string[];
  /** Cache keys of the controllers in body.controllers, in that order. */
  missing: string[];
}

/** The analysis drawn last, with the request it answers: time plots are simulated for the same design. */
export interface AnalysedDesign {
  request: AnalyzeRequest;
  revision: number;
  fingerprints: string[];
}

export interface SessionView {
  /** `session.analysis` is new: draw the frequency plots. */
  analysisReady(submission: Submission<unknown>): void;
  /** `session.simulations[name]` is new: draw that time plot. */
  simulationReady(name: TimeChannelName, submission: Submission<unknown>): void;
  /** The channel's current API issues (none: clear them). */
  issues(channel: ChannelName, issues: ValidationIssue[]): void;
  busy(channel: ChannelName, busy: boolean): void;
  /** Whether time plot `name` is on screen: a drag updates only those. */
  onScreen(name: TimeChannelName): boolean;
  /** Run `fn`, timing it for the bench. */
  timed<T>(task: string, fn: () => T): T;
}

type Client = Pick<typeof api, "analyze" | "simulate" | "stability"> & Partial<Pick<typeof api, "closedLoopCheck">>;

export class Session {
  /** The analysis the frequency plots show (a live one merged into the last full answer). */
  analysis: AnalyzeResponse | null = null;
  /** The last analysis that carried closed_loop (a committed one): drawn in the pseudo-sensitivity plot. */
  closedLoopAnalysis: AnalyzeResponse | null = null;
  private latestAnalysis: AnalysedDesign | null = null;
  simulations: Partial<Record<TimeChannelName, SimulateResponse>> = {};
  /** Whether the last change was part of a drag (short time horizons). */
  dragging = false;
  private readonly stability: StabilityTests;
  /** The simulated closed-loop curves (with a client that checks and an output for them). */
  readonly sweeps: ClosedLoopSweeps | null;
  private readonly busyChannels = new Set<ChannelName>();
  private readonly analyzeChannel: LatestRequestChannel<AnalyzeJob, AnalyzeResponse>;
  private readonly timeChannels: Record<TimeChannelName, LatestRequestChannel<TimeJob, SimulateResponse>>;
  private readonly dependencies = new DependencyMap();
  private readonly simulationCache = new LruCache<SimulationResult>(120);
  /** Live (partial) answers by request: a drag back over positions it has visited is drawn without a round trip. */
  private readonly liveAnswers = new LruCache<AnalyzeResponse>(128);
  private readonly lastRequestKey = new Map<ChannelName, string>();
  private lastLiveTimeRequestAt = -Infinity;
  private liveTimeTimer: ReturnType<typeof setTimeout> | null = null;

  constructor(private readonly controllerIds: readonly string[], private readonly store: { readonly state: DesignState },
    private readonly client: Client, private readonly view: SessionView, stability: StabilityOutput,
    sweeps?: SweepOutput) {
    this.stability = new StabilityTests(controllerIds, client, stability);
    const check = client.closedLoopCheck;
    this.sweeps = check && sweeps ? new ClosedLoopSweeps({ closedLoopCheck: check }, sweeps) : null;
    this.analyzeChannel = new LatestRequestChannel((job, signal) => this.runAnalysis(job, signal), {
      onResult: (answer, submission) => this.onAnalysis(answer, submission),
      onError: (error) => this.onChannelError("analyze", error),
      onBusyChange: (busy) => this.channelBusy("analyze", busy),
    });
    const timeChannel = (name: TimeChannelName) =>
      new LatestRequestChannel<TimeJob, SimulateResponse>((job, signal) => this.client.simulate(job.body, signal), {
        onResult: (response, submission) => {
          const job = submission.request;
          this.cacheSimulations(job, response);
          this.showSimulation(name, job.keys, submission);
          if (!submission.live && name !== "noise") this.prefetchLiveTime(name);
        },
        onError: (error) => this.onChannelError(name, error),
        onBusyChange: (busy) => this.channelBusy(name, busy),
      });
    this.timeChannels = { step: timeChannel("step"), sine: timeChannel("sine"), noise: timeChannel("noise") };
  }

  /** The first requests, for the design the page opens with. */
  start(design: DesignState, revision: number): void {
    this.requestAnalysis(design, revision, false);
    this.stability.request(design);
    this.checkTimeDomain(design);
  }

  /** The requests a change of the design calls for. */
  onChange(design: DesignState, change: Change): void {
    const parts = change.parts;
    const commit = parts.size === 0;
    this.dragging = change.live;
    if (!change.live && parts.has("visible") && this.closedLoopAnalysis) this.wantSweeps(design);
    if (commit || parts.has("params") || parts.has("plant") || parts.has("harmonicN") || parts.has("trigger")) {
      this.requestAnalysis(design, change.revision, change.live);
    }
    if (parts.has("plant")) this.checkTimeDomain(design);
    const designChanged = parts.has("params") || parts.has("trigger");
    if (!change.live && (commit || designChanged || parts.has("plant"))) this.stability.request(design);
    else if (change.live && designChanged) this.stability.markStale(design);
    // Time plots follow the analysis; without a parameter change (scenario edit, end of a drag) they are
    // requested now, for the analysis already drawn, if it describes the current design.
    const analysisCurrent = this.latestAnalysis !== null &&
      JSON.stringify(this.latestAnalysis.request) === JSON.stringify(analyzeRequest(this.controllerIds, design));
    // (the trigger's minimum reset interval enters the simulations only: the analysis stays current)
    if (analysisCurrent && (commit || parts.has("scenario") || parts.has("trigger"))) this.requestTime(change.revision);
    if (analysisCurrent && !change.live && parts.has("trigger") && this.closedLoopAnalysis) this.wantSweeps(design);
    this.holdSweeps(); // after the requests above: they hold it
  }

  /** The controllers a drag of `param` will change, when known (the dependency map). */
  changing(param: string): string[] | null {
    const request = this.latestAnalysis?.request;
    return request ? this.dependencies.of(request, param) : null;
  }

  private requestAnalysis(design: DesignState, revision: number, live: boolean): void {
    const full = analyzeRequest(this.controllerIds, design);
    // While dragging, the closed-loop harmonics (~40 % of the answer) and the margins are left out: the
    // pseudo-sensitivity plot and the margins table keep the last committed ones until the release.
    // Only the controllers the dragged parameter enters are asked for; none when the drag comes back onto the
    // design the plots show (a quick reversal, the answer to the step away still on its way).
    let job: AnalyzeJob = { full, body: live ? { ...full, closed_loop: false, margins: false } : full, base: null };
    const previous = this.latestAnalysis;
    if (live && previous && this.analysis) {
      const needed = this.dependencies.needed(previous.request, full);
      if (needed) {
        job = { full, base: this.analysis, body: { ...full, closed_loop: false, margins: false,
          controllers: full.controllers.filter((c) => needed.includes(c.preset)) } };
      }
    }
    // A live answer lacks closed_loop, so the committed request after it is a different one.
    this.submit("analyze", this.analyzeChannel, { request: job, revision, live },
      JSON.stringify(full) + (live ? "|live" : ""));
  }

  /** A plant without a time-domain model (a measured FRF) stops the time plots' requests and forgets their answers. */
  private checkTimeDomain(design: DesignState): void {
    if (plantSupportsTimeDomain(design.plant)) return;
    for (const name of TIME_CHANNELS) {
      this.timeChannels[name].cancel();
      this.lastRequestKey.delete(name);
      this.view.issues(name, []);
    }
    this.simulations = {};
  }

  private onAnalysis(answer: AnalyzeResponse, submission: Submission<AnalyzeJob>): void {
    const job = submission.request;
    let response = job.base ? mergeAnalysis(job.base, answer) : answer;
    if (job.body.margins === false && this.analysis) {
      // a live answer has no margins: keep the last known ones per controller until the release
      const known = new Map(this.analysis.results.map((r) => [r.id, r.margins]));
      response = { ...response, results: response.results.map((r) =>
        (r.margins ? r : { ...r, margins: known.get(r.id) ?? NO_MARGINS })) };
    }
    const fingerprints = this.view.timed("fingerprint", () => response.results.map(controllerFingerprint));
    const previous = this.latestAnalysis;
    if (previous && !job.base) this.dependencies.learn(previous.request, previous.fingerprints, job.full, fingerprints);
    this.analysis = response;
    if (job.body.closed_loop !== false) this.closedLoopAnalysis = response;
    this.latestAnalysis = { request: job.full, revision: submission.revision, fingerprints };
    this.view.issues("analyze", []);
    this.view.analysisReady({ ...submission, request: null });
    this.requestTime(submission.revision);
    // after the time plots' requests, which hold the sweeps until they are answered
    if (job.body.closed_loop !== false && !this.dragging) this.wantSweeps(this.store.state);
  }

  /**
   * A live job the client can answer is answered here: from an earlier answer to the same request, or, needing no
   * controller, from its base (the design the plots show). Through the channel all the same, so that an answer
   * still in flight for another design cannot land after it.
   */
  private runAnalysis(job: AnalyzeJob, signal: AbortSignal): Promise<AnalyzeResponse> {
    if (job.base === null) return this.client.analyze(job.body, signal);
    if (job.body.controllers.length === 0) return Promise.resolve({ freq_hz: job.base.freq_hz, results: [] });
    const key = hashString(JSON.stringify(job.body));
    const known = this.liveAnswers.get(key);
    if (known) return Promise.resolve(known);
    return this.client.analyze(job.body, signal).then((answer) => {
      this.liveAnswers.put(key, answer);
      return answer;
    });
  }

  /**
   * Simulate the design of the latest analysis (step, sine, noise). Controllers whose simulation is cached
   * (same analysed response, plant and scenario) are not sent again; if all are cached the plot is drawn now.
   */
  private requestTime(revision: number): void {
    const design = this.store.state;
    const analysis = this.latestAnalysis;
    if (!analysis || !this.analysis || !simulable(analysis, design)) return;
    // While dragging, only the time plots on screen follow (the others catch up on release): off screen they
    // would take server and main-thread time from the frequency plots for nothing anyone sees.
    const channels = this.dragging ? LIVE_TIME_CHANNELS.filter((name) => this.view.onScreen(name)) : TIME_CHANNELS;
    if (channels.length === 0) return;
    if (this.liveTimeTimer !== null) {
      clearTimeout(this.liveTimeTimer);
      this.liveTimeTimer = null;
    }
    if (this.dragging) {
      const waitMs = this.lastLiveTimeRequestAt + LIVE_TIME_INTERVAL_MS - performance.now();
      if (waitMs > 0) {
        this.liveTimeTimer = setTimeout(() => {
          this.liveTimeTimer = null;
          if (this.latestAnalysis) this.requestTime(this.latestAnalysis.revision);
        }, waitMs);
        return;
      }
      this.lastLiveTimeRequestAt = performance.now();
    }
    for (const name of channels) {
      const job = this.timeJob(name, analysis, design, this.dragging);
      const submission = { revision, live: this.dragging };
      if (job.missing.length === 0) {
        this.timeChannels[name].cancel(); // whatever is in flight is older than this
        this.lastRequestKey.delete(name);
        this.showSimulation(name, job.keys, { ...submission, request: null });
        continue;
      }
      this.submit(name, this.timeChannels[name], { ...submission, request: job }, JSON.stringify(job.body));
    }
  }

  /** The simulation time plot `name` needs for the analysed design (short horizons when `live`). */
  private timeJob(name: TimeChannelName, analysis: AnalysedDesign, design: DesignState, live: boolean): TimeJob {
    const scenario = scenarioRequest(name, design, live);
    const measurement = measurementRequest(design);
    const context = JSON.stringify([analysis.request.plant, scenario, measurement, SAMPLE_RATE_HZ, maxTimePoints(live),
      PLOT_SIGNALS[name]]);
    const keys = analysis.fingerprints.map((fingerprint) => `${fingerprint}|${hashString(context)}`);
    const missingAt = keys.flatMap((key, i) => (this.simulationCache.has(key) ? [] : [i]));
    const body = simulateRequest(analysis.request, missingAt.map((i) => analysis.request.controllers[i]), name,
      scenario, live, measurement);
    return { body, keys, missing: missingAt.map((i) => keys[i]) };
  }

  /**
   * A committed design's full-horizon step or sine plot is drawn: simulate, in the background, the short horizons
   * a drag would ask for, so that a drag's first time request is for the controllers it changes only, not all
   * eight. Only for plots on screen (a drag leaves the others alone). Not shown as busy: nothing waits for it. A
   * prefetch that fails leaves nothing cached; the drag asks again.
   */
  private prefetchLiveTime(name: (typeof LIVE_TIME_CHANNELS)[number]): void {
    const analysis = this.latestAnalysis;
    const design = this.store.state;
    if (!analysis || this.dragging || !this.view.onScreen(name) || !simulable(analysis, design)) return;
    const job = this.timeJob(name, analysis, design, true);
    if (job.missing.length === 0) return;
    this.client.simulate(job.body).then((response) => this.cacheSimulations(job, response), () => undefined);
  }

  /** Keep the answer's simulations under the cache keys of the controllers the job asked for. */
  private cacheSimulations(job: TimeJob, response: SimulateResponse): void {
    response.results.forEach((result, i) => {
      if (job.missing[i]) this.simulationCache.put(job.missing[i], result);
    });
  }

  /** Hand a time plot the cached simulations (every key of `keys` that is there). */
  private showSimulation(name: TimeChannelName, keys: string[], submission: Submission<unknown>): void {
    const results = keys.flatMap((key) => {
      const hit = this.simulationCache.get(key);
      return hit ? [hit] : [];
    });
    this.simulations[name] = { results };
    this.view.issues(name, []);
    this.view.simulationReady(name, submission);
  }

  private channelBusy(name: ChannelName, busy: boolean): void {
    if (busy) this.busyChannels.add(name);
    else this.busyChannels.delete(name);
    this.view.busy(name, busy);
    this.holdSweeps();
  }

  /** The simulated closed-loop curves wait for the end of a drag and for the plots' requests. */
  private holdSweeps(): void {
    this.sweeps?.hold(this.dragging || this.busyChannels.size > 0);
  }

  /** The simulated closed-loop curves of the controllers shown, for the committed design. */
  private wantSweeps(design: DesignState): void {
    this.sweeps?.want(design, this.controllerIds.filter((id) => design.visible[id] ?? true));
  }

  private submit<Request, Response>(name: ChannelName, channel: LatestRequestChannel<Request, Response>,
    submission: Submission<Request>, key = JSON.stringify(submission.request)): void {
    if (this.lastRequestKey.get(name) === key) return;
    this.lastRequestKey.set(name, key);
    channel.submit(submission);
  }

  private onChannelError(name: ChannelName, error: unknown): void {
    this.lastRequestKey.delete(name); // allow the same request again (e.g. after a network error)
    this.view.issues(name, errorIssues(error));
  }
}

/** Whether the design's plant, and the one the analysis was made for, have a time-domain model. */
function simulable(analysis: { request: AnalyzeRequest }, design: DesignState): boolean {
  return plantSupportsTimeDomain(design.plant) && analysis.request.plant.kind !== "frd";
}
