import { describe, expect, it } from "vitest";
import { LatestRequestChannel } from "../src/scheduler";

interface Pending {
  request: number;
  signal: AbortSignal;
  resolve: (value: string) => void;
  reject: (error: unknown) => void;
}

function harness() {
  const started: Pending[] = [];
  const applied: string[] = [];
  const errors: unknown[] = [];
  const channel = new LatestRequestChannel<number, string>(
    (request, signal) =>
      new Promise<string>((resolve, reject) => {
        started.push({ request, signal, resolve, reject });
        signal.addEventListener("abort", () => reject(new DOMException("aborted", "AbortError")));
      }),
    { onResult: (response) => applied.push(response), onError: (error) => errors.push(error) },
  );
  return { channel, started, applied, errors };
}

const tick = () => new Promise((resolve) => setTimeout(resolve, 0));

describe("LatestRequestChannel", () => {
  it("keeps one request in flight while dragging and sends only the latest waiting one", async () => {
    const { channel, started, applied } = harness();
    channel.submit({ request: 1, revision: 1, live: true });
    channel.submit({ request: 2, revision: 2, live: true });
    channel.submit({ request: 3, revision: 3, live: true });
    expect(started.map((p) => p.request)).toEqual([1]);
    started[0].resolve("r1");
    await tick();
    expect(applied).toEqual(["r1"]);
    expect(started.map((p) => p.request)).toEqual([1, 3]);
    started[1].resolve("r3");
    await tick();
    expect(applied).toEqual(["r1", "r3"]);
    expect(channel.busy).toBe(false);
  });

  it("sends the waiting request before applying the answer in flight", async () => {
    const startedWhenApplied: number[] = [];
    const started: Pending[] = [];
    const channel = new LatestRequestChannel<number, string>(
      (request, signal) => new Promise<string>((resolve, reject) => started.push({ request, signal, resolve, reject })),
      { onResult: () => startedWhenApplied.push(started.length), onError: () => undefined },
    );
    channel.submit({ request: 1, revision: 1, live: true });
    channel.submit({ request: 2, revision: 2, live: true });
    started[0].resolve("r1");
    await tick();
    expect(startedWhenApplied).toEqual([2]); // request 2 was on its way while r1 was applied
    expect(channel.busy).toBe(true);
    started[1].resolve("r2");
    await tick();
    expect(startedWhenApplied).toEqual([2, 2]);
    expect(channel.busy).toBe(false);
  });

  it("aborts the stale request in flight on a committed change", async () => {
    const { channel, started, applied } = harness();
    channel.submit({ request: 1, revision: 1, live: true });
    channel.submit({ request: 2, revision: 2, live: false });
    expect(started[0].signal.aborted).toBe(true);
    expect(started.map((p) => p.request)).toEqual([1, 2]);
    started[0].resolve("late r1");
    started[1].resolve("r2");
    await tick();
    expect(applied).toEqual(["r2"]);
    expect(channel.abortedCount).toBe(1);
  });

  it("reports errors of the latest request and keeps working", async () => {
    const { channel, started, applied, errors } = harness();
    channel.submit({ request: 1, revision: 1, live: false });
    started[0].reject(new Error("422"));
    await tick();
    expect(errors).toHaveLength(1);
    channel.submit({ request: 2, revision: 2, live: false });
    started[1].resolve("r2");
    await tick();
    expect(applied).toEqual(["r2"]);
  });
});
