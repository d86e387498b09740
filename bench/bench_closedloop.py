"""Benchmark of the simulated closed-loop frequency response (a script, not a test).

The eight presets × 40 log-spaced frequencies (1 Hz – 1 kHz), unit sine on the reference, on the stage model:

1. the previous check (one simulate() per controller and frequency, settling max(1 s, 30/f) then 20 periods)
   against the periodic-steady-state check (:func:`resetlab.core.closedloop.check_many`) with each controller's
   settling cap and with one 3 s cap for all (``max_settle_s=3``), same process, medians;
2. the largest deviation of the error peaks from long runs (at f itself: 12 s, max |e| over the last 4 s; 400 s and
   the last 10 s for a controller whose settling cap exceeds 3 s), over the lanes that reached steady state and,
   separately, over those that did not, with each controller's caps and with 3 s caps.

Run: .venv/bin/python bench/bench_closedloop.py [--old-runs 3] [--new-runs 5]
"""

import argparse
import statistics
import time

import numpy as np

from resetlab.core import closedloop, loop, steadystate
from resetlab.core.discrete import discretise_controller, discretise_plant, run_kernel
from resetlab.core.plants import stage_plant
from resetlab.core.presets import PRESETS, preset
from resetlab.core.simulate import FS_HZ, Scenario, _scenario_arrays, simulate


def _periods_window(f_hz, fs_hz, min_periods):  # the previous check's window (copied to keep the comparison)
    for p in range(min_periods, min_periods + 2000):
        n = p * fs_hz / f_hz
        if abs(n - round(n)) < 1e-9:
            return round(n)
    return round(min_periods * fs_hz / f_hz)


def old_check(controller, plant, freq_hz, periods=20):
    """The previous method's simulation cost and peak: a fixed run per frequency."""
    peaks = []
    for f in freq_hz:
        settle = max(1.0, 30.0 / f)
        n_win = _periods_window(f, FS_HZ, periods)
        sc = Scenario("sine", "reference", 1.0, float(f), duration_s=settle + n_win / FS_HZ)
        r = simulate([controller], plant, sc, settle_s=settle, max_points=None)[0]
        peaks.append(float(np.abs(r.e[-n_win:]).max()) if r.stable and r.e is not None else np.nan)
    return peaks


def long_peaks(controller, plant, freq_hz, duration_s=12.0, last_s=4.0):
    dc = discretise_controller(loop.scaled_system(controller, plant)[0], FS_HZ)
    dp = discretise_plant(plant, FS_HZ)
    scs = [Scenario("sine", "reference", 1.0, float(f), duration_s=duration_s) for f in freq_hz]
    ref, dist, noise, limit = _scenario_arrays(scs, FS_HZ, 0.0, 0)
    e, _, _, _ = run_kernel([dc] * len(scs), dp, np.arange(len(scs)), ref, dist, noise, 0.0, limit, 0, True, threads=2)
    return np.abs(e[:, -round(last_s * FS_HZ) :]).max(axis=1)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--old-runs", type=int, default=3)
    ap.add_argument("--new-runs", type=int, default=5)
    args = ap.parse_args()
    plant = stage_plant()
    ctls = [preset(p) for p in PRESETS]
    f = np.geomspace(1.0, 1000.0, 40)
    closedloop.check_many(ctls[:1], plant, [100.0])  # JIT / cache load outside the timings
    times: dict[str, list[float]] = {"caps": [], "3 s": [], "old": []}
    pts = {}
    for _ in range(args.new_runs):
        for which, settle in (("caps", None), ("3 s", 3.0)):
            t = time.perf_counter()
            pts[which] = closedloop.check_many(ctls, plant, f, max_settle_s=settle)
            times[which].append(time.perf_counter() - t)
    for _ in range(args.old_runs):
        t = time.perf_counter()
        for c in ctls:
            old_check(c, plant, f)
        times["old"].append(time.perf_counter() - t)
    mo, mc, m3 = (statistics.median(times[k]) for k in ("old", "caps", "3 s"))
    print(f"8 controllers x 40 frequencies (1 Hz - 1 kHz), reference, stage model, {FS_HZ:g} Hz")
    print(f"  previous check (fixed runs)          median {mo:.2f} s over {args.old_runs} runs")
    print(f"  steady state, each controller's cap  median {mc:.2f} s over {args.new_runs} runs   ratio {mo / mc:.1f}x")
    print(f"  steady state, 3 s caps               median {m3:.2f} s                 caps / 3 s {mc / m3:.2f}x")
    systems = [loop.scaled_system(c, plant)[0] for c in ctls]
    caps = [steadystate.settle_cap_s(s, plant) for s in systems]
    print("  settling caps: " + ", ".join(f"{c.name} {cap:.0f} s" for c, cap in zip(ctls, caps, strict=True)))
    longs = [
        long_peaks(c, plant, f, 400.0, 10.0) if cap > steadystate.MAX_SETTLE_S else long_peaks(c, plant, f)
        for c, cap in zip(ctls, caps, strict=True)
    ]
    for which, rows in pts.items():
        worst_c, worst_n, n_conv = (0.0, ""), (0.0, ""), 0
        for c, row, lps in zip(ctls, rows, longs, strict=True):
            for p, lp in zip(row, lps, strict=True):
                d = abs(20 * np.log10(p.simulated_peak / lp))
                where = f"{c.name} at {p.freq_hz:.3g} Hz"
                if p.converged:
                    n_conv += 1
                    worst_c = max(worst_c, (d, where))
                else:
                    worst_n = max(worst_n, (d, where))
        print(f"  {which}: reached steady state in {n_conv} of {len(ctls) * f.size} lanes; largest |peak deviation|")
        print(f"    vs long runs: converged {worst_c[0]:.4f} dB ({worst_c[1]}), not {worst_n[0]:.4f} dB ({worst_n[1]})")


if __name__ == "__main__":
    main()
