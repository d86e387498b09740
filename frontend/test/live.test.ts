import { afterEach, beforeEach, describe, expect, it, vi } from "vitest";
import { ApiError, isAbortError, LiveSocket, type SocketLike } from "../src/api";

/** A WebSocket the test drives: it records what was sent and answers when told. */
class FakeSocket {
  static readonly CONNECTING = 0;
  static readonly OPEN = 1;
  static readonly CLOSED = 3;
  static made: FakeSocket[] = [];
  readyState = FakeSocket.CONNECTING;
  sent: { id: number; path: string; body: unknown }[] = [];
  onopen: (() => void) | null = null;
  onmessage: ((event: { data: string }) => void) | null = null;
  onclose: (() => void) | null = null;

  constructor(readonly url: string) {
    FakeSocket.made.push(this);
  }

  send(text: string): void {
    this.sent.push(JSON.parse(text));
  }

  open(): void {
    this.readyState = FakeSocket.OPEN;
    this.onopen?.();
  }

  reply(message: object): void {
    this.onmessage?.({ data: JSON.stringify(message) });
  }

  close(): void {
    this.readyState = FakeSocket.CLOSED;
    this.onclose?.();
  }
}

const fake = (url: string) => new FakeSocket(url) as unknown as SocketLike;
const fetchMock = vi.fn();

beforeEach(() => {
  FakeSocket.made = [];
  fetchMock.mockReset();
  fetchMock.mockImplementation(async (path: string, init: RequestInit) =>
    new Response(JSON.stringify({ via: "http", path, body: JSON.parse(String(init.body)) }), { status: 200 }));
  vi.stubGlobal("WebSocket", FakeSocket); // the page has WebSocket (without it LiveSocket stays on HTTP)
  vi.stubGlobal("fetch", fetchMock);
});

afterEach(() => {
  vi.unstubAllGlobals();
});

function openSocket(): { live: LiveSocket; socket: FakeSocket } {
  const live = new LiveSocket(() => "ws://host/api/live", fake);
  live.connect();
  const socket = FakeSocket.made[0];
  socket.open();
  return { live, socket };
}

describe("LiveSocket", () => {
  it("stays on HTTP in a page without WebSocket", async () => {
    vi.stubGlobal("WebSocket", undefined);
    const live = new LiveSocket(() => "ws://host/api/live", fake);
    expect(await live.post("simulate", { a: 2 })).toMatchObject({ via: "http", path: "api/simulate" });
    expect(FakeSocket.made).toHaveLength(0);
  });

  it("goes over HTTP while the socket is not open", async () => {
    const live = new LiveSocket(() => "ws://host/api/live", fake);
    const answer = await live.post("analyze", { a: 1 });
    expect(answer).toEqual({ via: "http", path: "api/analyze", body: { a: 1 } });
    expect(FakeSocket.made).toHaveLength(1); // … and starts connecting
    expect(FakeSocket.made[0].url).toBe("ws://host/api/live");
  });

  it("sends {id, path, body} and resolves with the body of the answer with that id", async () => {
    const { live, socket } = openSocket();
    const answers: { path: string; serverMs: number }[] = [];
    live.onAnswer = (answer) => answers.push(answer);
    const first = live.post("analyze", { n: 1 });
    const second = live.post("simulate", { n: 2 });
    expect(socket.sent.map((m) => [m.path, m.body])).toEqual([["analyze", { n: 1 }], ["simulate", { n: 2 }]]);
    // answers come back in the order they finish
    socket.reply({ id: socket.sent[1].id, status: 200, server_ms: 3.5, body: { second: true } });
    socket.reply({ id: socket.sent[0].id, status: 200, server_ms: 1.25, body: { first: true } });
    expect(await first).toEqual({ first: true });
    expect(await second).toEqual({ second: true });
    expect(answers.map((a) => [a.path, a.serverMs])).toEqual([["simulate", 3.5], ["analyze", 1.25]]);
    expect(fetchMock).not.toHaveBeenCalled();
  });

  it("rejects a refusal with an ApiError carrying the issues", async () => {
    const { live, socket } = openSocket();
    const request = live.post("analyze", {});
    socket.reply({ id: socket.sent[0].id, status: 422,
      detail: [{ loc: ["body", "controllers", 0, "params", "k_p"], msg: "outside [0.001, 1000]", type: "value_error" }] });
    const error = await request.catch((e: unknown) => e);
    expect(error).toBeInstanceOf(ApiError);
    expect((error as ApiError).status).toBe(422);
    expect((error as ApiError).issues[0].loc).toEqual(["body", "controllers", 0, "params", "k_p"]);
    expect((error as ApiError).message).toBe("outside [0.001, 1000]");
  });

  it("an aborted request rejects with AbortError and its late answer is ignored", async () => {
    const { live, socket } = openSocket();
    const abort = new AbortController();
    const request = live.post("analyze", { n: 1 }, abort.signal);
    abort.abort();
    expect(isAbortError(await request.catch((e: unknown) => e))).toBe(true);
    socket.reply({ id: socket.sent[0].id, status: 200, body: {} }); // nothing to resolve, no throw
    const next = live.post("analyze", { n: 2 });
    socket.reply({ id: socket.sent[1].id, status: 200, body: { n: 2 } });
    expect(await next).toEqual({ n: 2 });
  });

  it("requests unanswered when the socket closes are sent again over HTTP", async () => {
    const { live, socket } = openSocket();
    const request = live.post("simulate", { n: 7 });
    socket.close();
    expect(await request).toEqual({ via: "http", path: "api/simulate", body: { n: 7 } });
    expect(await live.post("analyze", { n: 8 })).toMatchObject({ via: "http" }); // closed: HTTP, no new socket yet
    expect(FakeSocket.made).toHaveLength(1);
  });

  it("after a failure waits longer before each new attempt, and starts over once connected", () => {
    let now = 0;
    vi.spyOn(performance, "now").mockImplementation(() => now);
    const live = new LiveSocket(() => "ws://host/api/live", fake, 1000, 4000);
    const attemptsAt = [];
    for (now = 0; now <= 12_000; now += 250) {
      const before = FakeSocket.made.length;
      live.connect();
      if (FakeSocket.made.length > before) {
        attemptsAt.push(now);
        FakeSocket.made.at(-1)!.close(); // refused
      }
    }
    expect(attemptsAt).toEqual([0, 1000, 3000, 7000, 11000]); // waits of 1, 2, 4, 4 s
    now += 4000;
    live.connect();
    FakeSocket.made.at(-1)!.open();
    FakeSocket.made.at(-1)!.close();
    now += 1000;
    live.connect(); // back to 1 s after a socket that was open
    expect(FakeSocket.made).toHaveLength(7);
  });
});

describe("api.analyze and api.simulate", () => {
  it("use the socket for answers up to LIVE_MAX_VALUES and HTTP for larger ones", async () => {
    vi.stubGlobal("location", { href: "http://host:8000/app/" });
    const { api, LIVE_MAX_VALUES } = await import("../src/api");
    const analyze = (controllers: number) => ({ plant: { kind: "stage" }, harmonics: 3,
      controllers: Array.from({ length: controllers }, () => ({ preset: "pid" })),
      grid: { f_min_hz: 1, f_max_hz: 100, points: 320 } }) as unknown as Parameters<typeof api.analyze>[0];
    await api.analyze(analyze(1)); // the first call opens the socket and goes over HTTP
    const socket = FakeSocket.made.at(-1)!;
    expect(socket.url).toBe("ws://host:8000/app/api/live");
    socket.open();
    expect(LIVE_MAX_VALUES.analyze).toBe(4 * 320);
    const small = api.analyze(analyze(4));
    expect(socket.sent.map((m) => m.path)).toEqual(["analyze"]);
    socket.reply({ id: socket.sent[0].id, status: 200, body: { results: [] } });
    expect(await small).toEqual({ results: [] });
    expect(await api.analyze(analyze(5))).toMatchObject({ via: "http", path: "api/analyze" });
    const simulate = (controllers: number, maxPoints: number) => ({ controllers: Array(controllers).fill({ preset: "pid" }),
      max_points: maxPoints }) as unknown as Parameters<typeof api.simulate>[0];
    expect(await api.simulate(simulate(8, 2000))).toMatchObject({ via: "http", path: "api/simulate" });
    void api.simulate(simulate(8, 500));
    expect(socket.sent.map((m) => m.path)).toEqual(["analyze", "simulate"]);
    expect(fetchMock).toHaveBeenCalledTimes(3);
  });
});
