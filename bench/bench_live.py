"""/api/health latency while /api/live sockets keep the server busy: idle, 1 busy socket, 50 busy sockets.

Starts `resetlab serve --no-viser` on a loopback port. A busy socket keeps `--pending` analyses in flight at all
times (each answered one is replaced at once), each a drag step's analysis (CgLp-PI²D, 320 points, n <= 3, no
margins, no closed loop) with its own ω_r, so nothing comes from a cache. The sockets run in a child process
(asyncio, answers counted, not parsed); this process asks /api/health over one keep-alive connection every 20 ms
and prints its latency p50 / p95 / max per phase, each as a ratio against the idle phase, and the sockets'
answers per second. Both share the 2 cores with the server, so the ratios, not the absolute times, are the figures.
Run: .venv/bin/python bench/bench_live.py [--samples 150] [--pending 8] [--port 8831]
"""

from __future__ import annotations

import argparse
import asyncio
import http.client
import json
import os
import signal
import statistics
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def drag_step(w_r_rad_s: float) -> dict:
    return {
        "controllers": [{"preset": "cglp_pi2d", "params": {"w_r_rad_s": w_r_rad_s}}],
        "grid": {"f_min_hz": 1.0, "f_max_hz": 1000.0, "points": 320},
        "harmonics": 3,
        "margins": False,
        "closed_loop": False,
    }


async def _busy(url: str, sockets: int, pending: int) -> None:
    """The child: ``sockets`` sockets with ``pending`` analyses each in flight until killed; prints "ready" once
    every socket has had an answer, then every second the answers since the last line."""
    import websockets

    answers, ready = 0, asyncio.Event()
    refused: dict[str, int] = {}
    first: set[int] = set()
    counter = iter(range(10**9))

    async def one(k: int) -> None:
        nonlocal answers
        async with websockets.connect(url, max_size=None, compression=None) as ws:

            async def send() -> None:
                n = next(counter)
                body = drag_step(1000.0 + 0.001 * n)
                await ws.send(json.dumps({"id": n, "path": "analyze", "body": body}))

            for _ in range(pending):
                await send()
            async for message in ws:
                head = (message.encode() if isinstance(message, str) else message)[:40]
                if b'"status":200' in head:
                    answers += 1
                    first.add(k)
                else:
                    status = head.split(b'"status":')[-1][:3].decode()
                    refused[status] = refused.get(status, 0) + 1
                if len(first) == sockets:
                    ready.set()
                await send()

    tasks = [asyncio.ensure_future(one(k)) for k in range(sockets)]
    await ready.wait()
    print("ready", flush=True)
    while True:
        before = answers
        await asyncio.sleep(1.0)
        print(answers - before, flush=True)
        if refused:
            print("refused (status: count):", refused, file=sys.stderr, flush=True)
            refused.clear()
        for t in tasks:
            if t.done() and t.exception() is not None:
                raise t.exception()  # type: ignore[misc]


def health_latencies_ms(port: int, samples: int) -> list[float]:
    conn = http.client.HTTPConnection("127.0.0.1", port, timeout=30)
    out = []
    for _ in range(samples):
        t0 = time.perf_counter()
        conn.request("GET", "/api/health")
        r = conn.getresponse()
        r.read()
        assert r.status == 200, r.status
        out.append((time.perf_counter() - t0) * 1e3)
        time.sleep(0.02)
    conn.close()
    return out


def pct(xs: list[float], q: float) -> float:
    s = sorted(xs)
    return s[min(len(s) - 1, round(q * (len(s) - 1)))]


def phase(port: int, sockets: int, pending: int, samples: int) -> tuple[list[float], float | None]:
    if sockets == 0:
        return health_latencies_ms(port, samples), None
    child = subprocess.Popen(
        [sys.executable, __file__, "--child", str(sockets), "--pending", str(pending), "--port", str(port)],
        stdout=subprocess.PIPE,
        text=True,
    )
    try:
        assert child.stdout is not None
        line = child.stdout.readline().strip()
        assert line == "ready", f"the sockets did not start: {line!r}"
        counts: list[int] = []
        started = time.perf_counter()
        lat = health_latencies_ms(port, samples)
        elapsed = time.perf_counter() - started
        child.send_signal(signal.SIGTERM)
        rest, _ = child.communicate(timeout=30)
        counts = [int(x) for x in rest.split() if x.isdigit()]
        rate = sum(counts) / max(elapsed, 1e-9)
        return lat, rate
    finally:
        if child.poll() is None:
            child.kill()
            child.wait()


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--samples", type=int, default=150)
    ap.add_argument("--pending", type=int, default=8, help="analyses each socket keeps in flight")
    ap.add_argument("--port", type=int, default=8831)
    ap.add_argument("--child", type=int, default=0, help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.child:
        signal.signal(signal.SIGTERM, lambda *_: sys.exit(0))
        asyncio.run(_busy(f"ws://127.0.0.1:{args.port}/api/live", args.child, args.pending))
        return

    exe = [sys.executable, "-m", "resetlab.cli", "serve", "--no-viser", "--port", str(args.port)]
    server = subprocess.Popen(exe, cwd=ROOT, env=os.environ | {"PYTHONUNBUFFERED": "1"}, stdout=subprocess.DEVNULL)
    try:
        deadline = time.monotonic() + 60
        while True:
            try:
                health_latencies_ms(args.port, 1)
                break
            except OSError:
                if time.monotonic() > deadline or server.poll() is not None:
                    raise SystemExit("the server did not start") from None
                time.sleep(0.05)
        phase(args.port, 1, 2, 10)  # warm-up: python-control, the kernels, the first compile
        time.sleep(3.0)  # the server's warm-up thread finishes its imports
        rows = []
        for label, sockets in (("idle", 0), ("1 busy socket", 1), ("50 busy sockets", 50)):
            lat, rate = phase(args.port, sockets, args.pending, args.samples)
            rows.append((label, statistics.median(lat), pct(lat, 0.95), max(lat), rate))
        idle50, idle95 = rows[0][1], rows[0][2]
        print(f"/api/health over {args.samples} requests; busy sockets keep {args.pending} analyses each in flight")
        print("| phase | p50 (ms) | p95 (ms) | max (ms) | p50 / idle | p95 / idle | socket answers/s |")
        print("|---|---|---|---|---|---|---|")
        for label, p50, p95, mx, rate in rows:
            answers = "" if rate is None else f"{rate:.0f}"
            print(
                f"| {label} | {p50:.2f} | {p95:.2f} | {mx:.1f} | {p50 / idle50:.1f} | {p95 / idle95:.1f} | {answers} |"
            )
    finally:
        server.send_signal(signal.SIGINT)
        try:
            server.wait(20)
        except subprocess.TimeoutExpired:
            server.kill()


if __name__ == "__main__":
    main()
