"""Benchmark of the full analysis (a script, not a test).

The eight presets × 1000 log-spaced frequencies (0.1 Hz – 10 kHz), harmonics ≤ 9, margins and both closed loops,
a distinct design each run (no answer from a cache), on the stage model. ``--vary w_i`` (default) moves ω_i by
0.01 rad/s, a parameter of the PID that follows each reset part, whose responses are then reused (as while ω_i is
dragged); ``--vary gamma`` moves γ by 0.001, which changes every reset part (nothing reused but the plant's):

1. the server time of ``POST /api/analyze`` (its Server-Timing header, in-process client), median; taking turns
   with a fixed piece of numpy work (the baseline: batched 6 × 6 complex solves, complex exponentials and a
   (1000 × 10) @ (10 × 128) product, about the shapes of the analysis), so that the ratio of the two, measured in the
   same process at the same time, compares runs on a machine shared with other work;
2. the closed loops' peak of the predicted error over a period: the previous method (256 angles, then 129 around
   the best; copied into the bench) against :func:`resetlab.core.closedloop.peak_and_resets` on the same
   harmonics, taking turns, medians;
3. with ``--leaves``: one controller made of 40 identical first-order leaves in series (40 states), linear and
   with the whole series resetting, through the same route.

With ``resetlab serve``'s two analysis worker processes (``--analysis-workers 0``: in the request's thread). One
BLAS thread, as ``resetlab serve`` runs (several threads on small matrices wait for each other on a busy
machine). Run: .venv/bin/python bench/bench_analyze.py [--runs 15] [--leaves] [--analysis-workers 2] [--vary gamma]
"""

import argparse
import statistics
import time

import numpy as np
from fastapi.testclient import TestClient
from threadpoolctl import threadpool_limits

from resetlab.api import create_app
from resetlab.core import closedloop
from resetlab.core.plants import stage_plant
from resetlab.core.presets import PRESETS, preset


def baseline_work(rng=np.random.default_rng(0)):  # noqa: B008 - one generator for the whole run
    """A fixed piece of numpy work (about 10 ms on this machine, idle)."""
    M = rng.normal(size=(1000, 6, 6)) + 1j * rng.normal(size=(1000, 6, 6)) + 6 * np.eye(6)
    b = rng.normal(size=(1000, 6, 1)) + 0j
    z = 1j * rng.normal(size=20_000)
    a, c = rng.normal(size=(1000, 10)), rng.normal(size=(10, 128))
    for _ in range(12):
        np.linalg.solve(M, b)
        np.exp(z)
        a @ c


def previous_peak(E, points=256):  # the previous method, copied to keep the comparison
    orders = E.shape[0]
    step = 2 * np.pi / points
    n = np.arange(1, 2 * orders, 2)
    basis = np.exp(1j * n[:, None] * (np.arange(points) * step)[None, :])
    i = np.abs((E.T @ basis).imag).argmax(axis=1)
    theta = (i * step)[:, None] + np.linspace(-step, step, 129)[None, :]
    z = np.exp(1j * theta)
    z2, zn = z * z, z.copy()
    acc = E[0][:, None] * zn
    for k in range(1, orders):
        zn *= z2
        acc += E[k][:, None] * zn
    return np.abs(acc.imag).max(axis=1), closedloop.resets_per_period(E)


VARIED = {"w_i": ("w_i_rad_s", 94.28, 0.01), "gamma": ("gamma", 0.2, 0.001)}


def body(k, vary="w_i"):
    name, start, step = VARIED[vary]
    return {
        "controllers": [{"preset": p, "params": {name: start + step * k}} for p in PRESETS],
        "grid": {"f_min_hz": 0.1, "f_max_hz": 10_000.0, "points": 1000},
        "harmonics": 9,
        "closed_loop": True,
    }


def leaves(reset):
    series = {"series": [{"tf": {"num": [1], "den": [1, 1]}}] * 40} | ({"reset": 0} if reset else {})
    return {
        "controllers": [{"blocks": series}],
        "grid": {"f_min_hz": 0.1, "f_max_hz": 10_000.0, "points": 1000},
        "harmonics": 9,
        "closed_loop": True,
    }


def server_ms(r) -> float:
    assert r.status_code == 200, r.text[:300]
    return float(r.headers["server-timing"].split("dur=")[1])


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--runs", type=int, default=15)
    ap.add_argument("--leaves", action="store_true", help="also the 40-leaf series (about 20 s with reset)")
    ap.add_argument("--analysis-workers", type=int, default=2, help="worker processes, as resetlab serve runs")
    ap.add_argument(
        "--vary",
        choices=sorted(VARIED),
        default="w_i",
        help="the parameter moved between runs: w_i (the PID's: the reset parts' responses are reused) or gamma "
        "(every reset part changes)",
    )
    args = ap.parse_args()
    threadpool_limits(1, user_api="blas")
    app = create_app(static_dir=None, analysis_workers=args.analysis_workers)
    if app.state.computations.workers is not None:
        app.state.computations.workers.start()
    client = TestClient(app)
    client.post("/api/analyze", json=body(0, args.vary))
    baseline_work()
    served, base, ratios, size_mb = [], [], [], 0.0
    for k in range(1, args.runs + 1):
        r = client.post("/api/analyze", json=body(k, args.vary))
        t = time.perf_counter()
        baseline_work()
        base.append((time.perf_counter() - t) * 1e3)
        served.append(server_ms(r))
        ratios.append(served[-1] / base[-1])
        size_mb = len(r.content) / 1e6
    print(f"8 presets x 1000 frequencies, harmonics <= 9, margins, both closed loops, distinct designs ({args.vary})")
    print(
        f"  POST /api/analyze server time median {statistics.median(served):.1f} ms ({size_mb:.1f} MB of JSON); "
        f"numpy baseline median {statistics.median(base):.1f} ms; server time / baseline, median of the runs' "
        f"ratios {statistics.median(ratios):.2f}"
    )
    if args.leaves:
        for reset in (False, True):
            t = time.perf_counter()
            ms = server_ms(client.post("/api/analyze", json=leaves(reset)))
            print(f"  40 first-order leaves in series{', resetting' if reset else ''}: server time {ms:.0f} ms")

    plant, f = stage_plant(), np.logspace(-1, 4, 1000)
    Es = []
    for p in PRESETS:
        for target in ("reference", "disturbance"):
            cl = closedloop.closed_loop(preset(p), plant, f, 9, target)
            Es.append(np.vstack([cl.e1] + [cl.harmonics[n] for n in sorted(cl.harmonics)]))
    ts = {"previous": [], "now": []}
    worst = 0.0
    for i in range(2 * args.runs):
        which = "now" if i % 2 else "previous"
        t = time.perf_counter()
        out = [closedloop.peak_and_resets(E) if which == "now" else previous_peak(E) for E in Es]
        ts[which].append(time.perf_counter() - t)
        if which == "now":
            old = [previous_peak(E)[0] for E in Es]
            worst = max(worst, max(float(np.max(np.abs(a[0] / b - 1))) for a, b in zip(out, old, strict=True)))
    mp, mn = statistics.median(ts["previous"]) * 1e3, statistics.median(ts["now"]) * 1e3
    print(f"  peak + resets of the 16 closed loops: previous {mp:.1f} ms, now {mn:.1f} ms, ratio {mp / mn:.1f}x")
    print(f"  largest relative difference of the peaks: {worst:.1e}")


if __name__ == "__main__":
    main()
