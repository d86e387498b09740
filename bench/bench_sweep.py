"""Design-map sweeps: a 50 × 50 PM map on the local pool; 20 × 20 RMS of a 10 Hz sine disturbance (5 s runs) on the
local pool and on a 2-worker Dask LocalCluster (the ratio); the task sizes, and from them what a larger cluster would
do; the cost model's estimate against each measured time.

Run: .venv/bin/python bench/bench_sweep.py [--workers 2] [--no-dask]
Each sweep runs once to start (and warm) the pool's processes, then is timed.
"""

from __future__ import annotations

import argparse
import math
import statistics
import time

import numpy as np

from resetlab.api.sweeps import sweep_cost
from resetlab.core.simulate import Scenario
from resetlab.core.sweep import TIME_CHUNK_LANE_SAMPLES, make_spec, run_task, span, sweep, tasks

PM_GRID = {"w_r_rad_s": span(300, 3000, 50, "log"), "gamma": span(-0.5, 0.5, 50)}
RMS_GRID = {"w_r_rad_s": span(300, 3000, 20, "log"), "gamma": span(-0.5, 0.5, 20)}
SINE = Scenario("sine", "disturbance", freq_hz=10.0, duration_s=5.0)


def timed(fn) -> tuple[float, object]:
    t0 = time.perf_counter()
    out = fn()
    return time.perf_counter() - t0, out


def task_seconds(spec, repeats: int = 3) -> float:
    """The median time of the spec's first chunk run in this process (its first call warms the caches)."""
    task = tasks(spec)[0]
    run_task(task)
    return statistics.median(timed(lambda: run_task(task))[0] for _ in range(repeats))


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--workers", type=int, default=None)
    ap.add_argument("--no-dask", action="store_true")
    args = ap.parse_args()

    pm_spec = make_spec("cglp_pi2d", PM_GRID, ["pm_deg"])
    rms_spec = make_spec("cglp_pi2d", RMS_GRID, ["rms"], scenario=SINE)
    sweep("cglp_pi2d", {"gamma": [0.0, 0.5]}, ["pm_deg", "rms"], scenario=SINE, workers=args.workers)  # start the pool

    t_pm, r_pm = timed(lambda: sweep("cglp_pi2d", PM_GRID, ["pm_deg"], workers=args.workers))
    t_rms, r_rms = timed(lambda: sweep("cglp_pi2d", RMS_GRID, ["rms"], scenario=SINE, workers=args.workers))
    where = r_pm.where  # type: ignore[attr-defined]
    slots = int(where.split("(")[1].split()[0])
    pm_task, rms_task = task_seconds(pm_spec), task_seconds(rms_spec)
    pm_tasks, rms_tasks = len(tasks(pm_spec)), len(tasks(rms_spec))
    est_pm, est_rms = sweep_cost(pm_spec, slots), sweep_cost(rms_spec, slots)
    print(f"executor: {where}")
    print(
        f"50 × 50 PM map:            {t_pm:6.2f} s  ({pm_tasks} tasks of {pm_task * 1e3:.0f} ms in one process; "
        f"{pm_task / (pm_spec.cells / pm_tasks) * 1e3:.2f} ms per cell; "
        f"estimate {est_pm.work_s:.1f} s of work, measured CPU ≈ {pm_task * pm_tasks:.1f} s)"
    )
    print(
        f"20 × 20 RMS, 10 Hz, 5 s:   {t_rms:6.2f} s  ({rms_tasks} tasks of {rms_task * 1e3:.0f} ms; "
        f"estimate {est_rms.work_s:.1f} s of work, measured CPU ≈ {rms_task * rms_tasks:.1f} s)"
    )
    assert np.isfinite(r_pm["pm_deg"]).all() and np.isfinite(r_rms["rms"]).all()  # type: ignore[index]

    if not args.no_dask:
        from distributed import Client, LocalCluster

        with (
            LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster,
            Client(cluster) as client,
        ):
            sweep("cglp_pi2d", {"gamma": [0.0, 0.5]}, ["pm_deg", "rms"], scenario=SINE, client=client)
            t_dpm, d_pm = timed(lambda: sweep("cglp_pi2d", PM_GRID, ["pm_deg"], client=client))
            t_drms, d_rms = timed(lambda: sweep("cglp_pi2d", RMS_GRID, ["rms"], scenario=SINE, client=client))
        same = np.array_equal(d_pm["pm_deg"], r_pm["pm_deg"], equal_nan=True) and np.array_equal(  # type: ignore[index]
            d_rms["rms"],  # type: ignore[index]
            r_rms["rms"],  # type: ignore[index]
            equal_nan=True,
        )
        print(
            f"LocalCluster (2 workers):  PM map {t_dpm:.2f} s ({t_dpm / t_pm:.2f}× the pool), "
            f"RMS map {t_drms:.2f} s ({t_drms / t_rms:.2f}× the pool); same arrays: {same}"
        )
        # the cluster's cost per task beyond the pool's, from the map with many tasks (both under the same load)
        waves = math.ceil(pm_tasks / 2)
        overhead = max(0.0, (t_dpm - t_pm) / waves)
        print(f"  the cluster's cost per task beyond the pool's: {overhead * 1e3:.1f} ms (PM map, {pm_tasks} tasks)")
    else:
        overhead = 5e-3

    # a larger cluster: wall ≈ ceil(tasks / workers) × (task + overhead); the 50 × 50 × 12 scenarios × 60 s
    big_cells = 50 * 50 * 12
    per_cell_60s = rms_task / (rms_spec.cells / rms_tasks) * 60 / 5
    big_spec_chunk = max(1, TIME_CHUNK_LANE_SAMPLES // 600_000)
    big_tasks = math.ceil(big_cells / big_spec_chunk)
    print("a larger cluster (from the task sizes; one task per worker thread at a time):")
    for n in (2, 8, 32, 128):
        pm = math.ceil(pm_tasks / n) * (pm_task + overhead)
        rms = math.ceil(rms_tasks / n) * (rms_task + overhead)
        big = math.ceil(big_tasks / n) * (per_cell_60s * big_spec_chunk + overhead)
        print(
            f"  {n:4d} workers: PM map {pm:6.2f} s, RMS map {rms:6.2f} s, 50×50×12 scenarios×60 s {big / 60:7.1f} min"
        )


if __name__ == "__main__":
    main()
