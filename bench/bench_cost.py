"""The cost model (resetlab.core.cost) against measured time: a spread of requests per route, each computed with
the caches cleared; prints estimate, measured and their ratio (measured / estimate, which must stay below 1: the
model is an upper bound), and per route the median and the largest ratio.

Run: .venv/bin/python bench/bench_cost.py [--route analyze] [--max-estimate-s 25]
Requests whose estimate exceeds --max-estimate-s are listed, not run.
"""

from __future__ import annotations

import argparse
import statistics
import time
from typing import Any

from resetlab.api import compute
from resetlab.api.schemas import (
    AnalyzeRequest,
    ClosedLoopCheckRequest,
    SimulateRequest,
    StabilityRequest,
    TableRequest,
)
from resetlab.api.serialize import dumps
from resetlab.core import cost, describing
from resetlab.core.params import PRESETS as PRESET_NAMES

LEAF = {"tf": {"num": [1], "den": [1, 1]}}
PRESETS = list(PRESET_NAMES)


def grid(points: int) -> dict[str, Any]:
    return {"f_min_hz": 0.5, "f_max_hz": 1e4, "points": points}


def leaves(n: int, reset: bool = True) -> dict[str, Any]:
    return {"blocks": {"series": [LEAF] * n, **({"reset": 0} if reset else {})}}


def distinct(n: int) -> dict[str, Any]:
    """A series of n first-order sections with distinct poles (no clusters)."""
    return {"blocks": {"series": [{"tf": {"num": [1], "den": [1, 1 + 0.37 * k]}} for k in range(n)], "reset": 0}}


def analyze_cases() -> list[tuple[str, dict[str, Any]]]:
    out = []
    for F, h, cl, mg in [
        (1000, 9, True, True),
        (5000, 49, True, True),
        (20000, 99, True, False),
        (20000, 99, False, True),
        (20000, 9, True, True),
    ]:
        out.append(
            (
                f"8 presets F={F} h={h} cl={cl} mg={mg}",
                {
                    "controllers": [{"preset": p} for p in PRESETS],
                    "grid": grid(F),
                    "harmonics": h,
                    "closed_loop": cl,
                    "margins": mg,
                },
            )
        )
    out.append(
        (
            "16 cglp F=20000 h=99 cl",
            {
                "controllers": [{"preset": "cglp_pi2d", "params": {"w_r_rad_s": 1400.0 + k}} for k in range(16)],
                "grid": grid(20000),
                "harmonics": 99,
            },
        )
    )
    out.append(
        (
            "16 cglp F=20000 h=99 no cl",
            {
                "controllers": [{"preset": "cglp_pi2d", "params": {"w_r_rad_s": 1400.0 + k}} for k in range(16)],
                "grid": grid(20000),
                "harmonics": 99,
                "closed_loop": False,
            },
        )
    )
    out.append(
        (
            "4 cglp F=320 h=9 drag",
            {
                "controllers": [{"preset": "cglp_pi2d", "params": {"w_r_rad_s": 1400.0 + k}} for k in range(4)],
                "grid": grid(320),
                "harmonics": 9,
                "closed_loop": False,
                "margins": False,
            },
        )
    )
    for n in (10, 20, 30, 40):
        for F, h, cl, mg in [
            (1000, 9, False, False),
            (4000, 9, False, False),
            (200, 9, False, True),
            (1000, 49, True, False),
        ]:
            out.append(
                (
                    f"{n} equal leaves F={F} h={h} cl={cl} mg={mg}",
                    {"controllers": [leaves(n)], "grid": grid(F), "harmonics": h, "closed_loop": cl, "margins": mg},
                )
            )
    for n in (20, 40):
        out.append(
            (
                f"{n} distinct poles F=5000 h=49 cl mg",
                {"controllers": [distinct(n)], "grid": grid(5000), "harmonics": 49},
            )
        )
    out.append(
        (
            "4 × 40 equal leaves F=100 h=9",
            {
                "controllers": [leaves(40)] * 4,
                "grid": grid(100),
                "harmonics": 9,
                "closed_loop": False,
                "margins": False,
            },
        )
    )
    out.append(
        (
            "40 equal leaves linear F=20000 h=9",
            {"controllers": [leaves(40, reset=False)], "grid": grid(20000), "harmonics": 9},
        )
    )
    return out


def simulate_cases() -> list[tuple[str, dict[str, Any]]]:
    out = []
    for kind, dur, J in [
        ("step", 1.0, 8),
        ("sine", 10.0, 8),
        ("noise", 60.0, 8),
        ("noise", 120.0, 16),
        ("sine", 300.0, 1),
    ]:
        ctls = [{"preset": PRESETS[k % 8], "params": {"w_r_rad_s": 1400.0 + k}} for k in range(J)]
        out.append(
            (f"{J} presets {kind} {dur} s", {"controllers": ctls, "scenario": {"kind": kind, "duration_s": dur}})
        )
    out.append(
        (
            "4 × 40 equal leaves sine 30 s",
            {"controllers": [leaves(40)] * 4, "scenario": {"kind": "sine", "duration_s": 30.0}, "settle_s": 1.0},
        )
    )
    out.append(
        (
            "2 presets sine 10 s at 1 MHz",
            {
                "controllers": [{"preset": "pid"}, {"preset": "cglp_pi2d"}],
                "scenario": {"kind": "sine", "duration_s": 10.0},
                "fs_hz": 1e6,
            },
        )
    )
    return out


def check_cases() -> list[tuple[str, dict[str, Any]]]:
    f40 = [round(10 ** (k / 13), 4) for k in range(40)]
    return [
        ("8 presets × 40 freqs", {"controllers": [{"preset": p} for p in PRESETS], "freq_hz": f40}),
        ("cglp, pid × 40 freqs", {"controllers": [{"preset": "cglp_pi2d"}, {"preset": "pid"}], "freq_hz": f40}),
        (
            "c_iblpf × 5 freqs (slow settling)",
            {"controllers": [{"preset": "c_iblpf"}], "freq_hz": [1.0, 10.0, 50.0, 200.0, 1000.0]},
        ),
        (
            "16 cglp × 20 freqs",
            {
                "controllers": [{"preset": "cglp_pi2d", "params": {"w_r_rad_s": 1400.0 + k}} for k in range(16)],
                "freq_hz": f40[::2],
            },
        ),
    ]


def table_cases() -> list[tuple[str, dict[str, Any]]]:
    return [
        ("table 10 s", {"duration_s": 10.0}),
        ("table 60 s quantised", {"duration_s": 60.0, "quantization_um": 0.1}),
        ("table 120 s", {"duration_s": 120.0}),
    ]


def stability_cases() -> list[tuple[str, dict[str, Any]]]:
    return [
        ("8 presets pade 3", {"controllers": [{"preset": p} for p in PRESETS]}),
        ("8 presets pade 8", {"controllers": [{"preset": p} for p in PRESETS], "pade_order": 8}),
        ("20 distinct poles pade 8", {"controllers": [distinct(20)], "pade_order": 8}),
    ]


def _estimate(route: str, req: Any, comp: compute.Computations) -> cost.Cost:
    if route == "analyze":
        return compute.analyze_cost(req)
    plant = req.plant.to_core()
    if route == "simulate":
        return compute.simulate_cost(req, plant)
    if route == "closed_loop_check":
        return compute.check_cost(req, plant, [compute.controller(s, i) for i, s in enumerate(req.controllers)])
    if route == "table":
        return compute.table_cost(req, plant, compute.checked_params(req.params))
    extra = compute.plant_states(plant) + (req.pade_order if plant.delay_s > 0 else 0)
    return cost.stability([compute.controller(s, i).system.n_states + extra for i, s in enumerate(req.controllers)])


CASES = {
    "analyze": (analyze_cases, AnalyzeRequest, "analyze"),
    "simulate": (simulate_cases, SimulateRequest, "simulate"),
    "closed_loop_check": (check_cases, ClosedLoopCheckRequest, "closed_loop_check"),
    "table": (table_cases, TableRequest, "table"),
    "stability": (stability_cases, StabilityRequest, "stability"),
}


def clear() -> None:
    compute._ANALYSES.clear()
    compute._CONTROLLERS.clear()
    describing.clear_caches()


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--route", choices=list(CASES), action="append")
    ap.add_argument("--max-estimate-s", type=float, default=25.0)
    args = ap.parse_args()
    # measure past the budget too: the estimates are compared, not enforced
    cost.WORK_BUDGET_S = cost.ANSWER_BUDGET_BYTES = cost.MEMORY_BUDGET_BYTES = float("inf")
    comp = compute.Computations()
    # warm-up: imports (python-control, cvxpy) and the compiled kernels are not part of any request's cost
    comp.analyze(AnalyzeRequest.model_validate({"controllers": [{"preset": "cglp_pi2d"}, leaves(3)], "grid": grid(20)}))
    comp.simulate(SimulateRequest.model_validate({"controllers": [{"preset": "cglp_pi2d"}]}))
    comp.stability(StabilityRequest.model_validate({"controllers": [{"preset": "cglp_pi2d"}]}))
    comp.closed_loop_check(
        ClosedLoopCheckRequest.model_validate({"controllers": [{"preset": "pid"}], "freq_hz": [100.0]})
    )
    print(f"{'route':18} {'request':44} {'estimate s':>10} {'measured s':>10} {'ratio':>6} {'est MB':>8} {'MB':>8}")
    for route in args.route or list(CASES):
        make, model, method = CASES[route]
        ratios = []
        for name, body in make():
            req = model.model_validate(body)
            clear()
            est = _estimate(route, req, comp)
            if est.work_s > args.max_estimate_s:
                print(f"{route:18} {name:44} {est.work_s:10.3f} {'(not run)':>10}")
                continue
            clear()
            t0 = time.perf_counter()
            out = getattr(comp, method)(req)
            size = len(dumps(out))
            dt = time.perf_counter() - t0
            ratios.append(dt / est.work_s)
            print(
                f"{route:18} {name:44} {est.work_s:10.3f} {dt:10.3f} {dt / est.work_s:6.2f} "
                f"{est.answer_bytes / 1e6:8.2f} {size / 1e6:8.2f}",
                flush=True,
            )
        if ratios:
            print(f"{route:18} measured/estimate: median {statistics.median(ratios):.2f}, max {max(ratios):.2f}\n")


if __name__ == "__main__":
    main()
