"""The worst admissible requests, through a real server: for each route the largest request the cost model admits
(scaled by bisection until its estimate is just under the budget, the issue's probes among them), sent one after
another to ``resetlab serve`` in a subprocess; prints each request's time, answer size and the server's peak RSS
while it ran, and the server's RSS at the end.

Run: .venv/bin/python bench/worst_case.py [--port 8811]
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import threading
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import httpx

from resetlab.api import compute
from resetlab.api.schemas import (
    AnalyzeRequest,
    ClosedLoopCheckRequest,
    SimulateRequest,
    StabilityRequest,
    TableRequest,
)
from resetlab.core import cost
from resetlab.core.params import PRESETS as PRESET_NAMES

LEAF = {"tf": {"num": [1], "den": [1, 1]}}
PRESETS = list(PRESET_NAMES)
Body = dict[str, Any]


def estimate(path: str, body: Body) -> cost.Cost:
    if path == "analyze":
        return compute.analyze_cost(AnalyzeRequest.model_validate(body))
    if path == "simulate":
        req = SimulateRequest.model_validate(body)
        return compute.simulate_cost(req, req.plant.to_core())
    if path == "closed_loop_check":
        cr = ClosedLoopCheckRequest.model_validate(body)
        ctls = [compute.controller(s, i) for i, s in enumerate(cr.controllers)]
        return compute.check_cost(cr, cr.plant.to_core(), ctls)
    if path == "table":
        tr = TableRequest.model_validate(body)
        return compute.table_cost(tr, tr.plant.to_core(), compute.checked_params(tr.params))
    sr = StabilityRequest.model_validate(body)
    plant = sr.plant.to_core()
    extra = compute.plant_states(plant) + (sr.pade_order if plant.delay_s > 0 else 0)
    return cost.stability([compute.controller(s, i).system.n_states + extra for i, s in enumerate(sr.controllers)])


def fits(c: cost.Cost) -> bool:
    return (
        c.work_s <= cost.WORK_BUDGET_S
        and c.answer_bytes <= cost.ANSWER_BUDGET_BYTES
        and c.memory_bytes <= cost.MEMORY_BUDGET_BYTES
    )


def largest(path: str, make: Callable[[int], Body], lo: int, hi: int) -> tuple[int, Body, cost.Cost]:
    """The largest x in [lo, hi] whose request fits the budget (the cost grows with x)."""
    if not fits(estimate(path, make(lo))):
        raise SystemExit(f"{path}: even x={lo} is over the budget")
    while lo < hi:
        mid = (lo + hi + 1) // 2
        if fits(estimate(path, make(mid))):
            lo = mid
        else:
            hi = mid - 1
    return lo, make(lo), estimate(path, make(lo))


def grid(points: int) -> Body:
    return {"f_min_hz": 0.5, "f_max_hz": 1e4, "points": points}


def distinct_cglp(n: int) -> list[Body]:
    return [{"preset": "cglp_pi2d", "params": {"w_r_rad_s": 1400.25 + k}} for k in range(n)]


def cases() -> list[tuple[str, str, Callable[[int], Body], int, int]]:
    """(name, route, request of x, x range)."""
    f_log = [round(10 ** (k / 40), 4) for k in range(133)]  # 1 Hz … 2 kHz

    def chain(n: int) -> Body:  # a reset series of n first-order sections with distinct poles: its LMI is solved
        return {"blocks": {"series": [{"tf": {"num": [1], "den": [1, 1 + 0.37 * k]}} for k in range(n)], "reset": 0}}

    return [
        ("analyze: 16 controllers × F × 99 harmonics, closed loop (the issue's probe)", "analyze",
         lambda F: {"controllers": distinct_cglp(16), "grid": grid(F), "harmonics": 99}, 2, 20_000),
        ("analyze: 16 controllers × F × 99, no closed loop", "analyze",
         lambda F: {"controllers": distinct_cglp(16), "grid": grid(F), "harmonics": 99, "closed_loop": False},
         2, 20_000),
        ("analyze: 8 presets × F × 9, closed loop and margins", "analyze",
         lambda F: {"controllers": [{"preset": p} for p in PRESETS], "grid": grid(F)}, 2, 20_000),
        ("analyze: 40 equal leaves × F × 9 (no margins)", "analyze",
         lambda F: {"controllers": [{"blocks": {"series": [LEAF] * 40, "reset": 0}}], "grid": grid(F),
                    "margins": False}, 2, 20_000),
        ("analyze: n equal leaves with margins, 1000 × 9", "analyze",
         lambda n: {"controllers": [{"blocks": {"series": [LEAF] * n, "reset": 0}}], "grid": grid(1000)}, 2, 40),
        ("simulate: 16 controllers × noise of T s", "simulate",
         lambda T: {"controllers": distinct_cglp(16), "scenario": {"kind": "noise", "duration_s": float(T)}}, 1, 3600),
        ("simulate: 1 controller, sine of T s at 1 MHz", "simulate",
         lambda T: {"controllers": [{"preset": "cglp_pi2d"}], "fs_hz": 1e6,
                    "scenario": {"kind": "sine", "duration_s": float(T)}}, 1, 3600),
        ("closed_loop_check: 8 presets × F frequencies", "closed_loop_check",
         lambda F: {"controllers": [{"preset": p} for p in PRESETS], "freq_hz": f_log[:F]}, 1, 133),
        ("closed_loop_check: 16 CgLp × F frequencies", "closed_loop_check",
         lambda F: {"controllers": distinct_cglp(16), "freq_hz": f_log[:F]}, 1, 26),  # 30 M samples: the sanity cap
        ("table: T s, quantised", "table", lambda T: {"duration_s": float(T), "quantization_um": 0.1}, 1, 120),
        ("stability: one n-state controller, Padé 8", "stability",
         lambda n: {"controllers": [chain(n)], "pade_order": 8}, 1, 40),
        ("stability: 16 n-state controllers, Padé 3", "stability",
         lambda n: {"controllers": [chain(n)] * 16, "pade_order": 3}, 1, 40),
    ]  # fmt: skip


def rss_bytes(pid: int, key: str = "VmRSS") -> int:
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith(key + ":"):
            return int(line.split()[1]) * 1024
    return 0


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--port", type=int, default=8811)
    args = ap.parse_args()
    base = f"http://127.0.0.1:{args.port}"
    exe = Path(sys.executable).with_name("resetlab")
    server = subprocess.Popen([str(exe), "serve", "--port", str(args.port), "--no-viser"])
    try:
        for _ in range(300):
            try:
                if httpx.get(f"{base}/api/health", timeout=1).status_code == 200:
                    break
            except httpx.HTTPError:
                time.sleep(0.1)
        print(f"server up, RSS {rss_bytes(server.pid) / 1e6:.0f} MB")
        print(f"{'request':74} {'x':>6} {'est s':>6} {'time s':>7} {'MB':>7} {'peak RSS MB':>11}")
        worst_time = 0.0
        for name, path, make, lo, hi in cases():
            x, body, est = largest(path, make, lo, hi)
            peak = [rss_bytes(server.pid)]
            done = threading.Event()

            def watch(peak: list[int] = peak, done: threading.Event = done) -> None:
                while not done.wait(0.02):
                    peak[0] = max(peak[0], rss_bytes(server.pid))

            t = threading.Thread(target=watch)
            t.start()
            t0 = time.perf_counter()
            r = httpx.post(f"{base}/api/{path}", json=body, timeout=120)
            dt = time.perf_counter() - t0
            done.set()
            t.join()
            worst_time = max(worst_time, dt)
            status = "" if r.status_code == 200 else f"  status {r.status_code}: {r.text[:200]}"
            mb, peak_mb = len(r.content) / 1e6, peak[0] / 1e6
            print(f"{name:74} {x:6} {est.work_s:6.2f} {dt:7.2f} {mb:7.1f} {peak_mb:11.0f}{status}", flush=True)
        print(
            f"worst time {worst_time:.2f} s; server RSS at the end {rss_bytes(server.pid) / 1e6:.0f} MB, "
            f"peak {rss_bytes(server.pid, 'VmHWM') / 1e6:.0f} MB"
        )
    finally:
        server.terminate()
        server.wait(10)


if __name__ == "__main__":
    main()
