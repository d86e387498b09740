"""Benchmark: DF/HOSIDF of the eight presets × 1000 log-spaced frequencies (0.1 Hz–10 kHz) × n = 1, 3, …, 9.

Prints the median time of the vectorised kernel and its ratio against the per-frequency expm transcription
(``hosidf_reference``) run in the same process. Goal: ≤ 10 ms and ≥ 150×.
Then one step of an ω_r drag as the tuning session asks for it (CgLp-PI²D on the stage, the UI's 320 points,
n = 1, 3, a new ω_r each time: compile, normalise, analyse) with the controller split at its linear tail
(``Block.split_linear_tail``, as served) against the same matrices evaluated whole, interleaved in this process.
Run: .venv/bin/python bench/bench_describing.py
"""

import dataclasses
import statistics
import time

import numpy as np

from resetlab.core import describing
from resetlab.core.analysis import analyze
from resetlab.core.blocks import state_space
from resetlab.core.describing import hosidf_reference, hosidf_w
from resetlab.core.plants import stage_plant
from resetlab.core.presets import PRESETS, all_presets, preset, structure

ORDERS = [1, 3, 5, 7, 9]
W = 2 * np.pi * np.logspace(-1, 4, 1000)


def fast(systems):
    describing._RESPONSES_BY_CONTENT.clear()  # the grid responses are computed, not looked up
    for s in systems:
        hosidf_w(s, W, ORDERS)


def reference(systems):
    for s in systems:
        for n in ORDERS:
            hosidf_reference(s, W, n)


def main(repeats: int = 51):
    systems = [c.system for c in all_presets()]
    fast(systems)  # build the per-controller decompositions (cached, as in a live session)
    t_fast = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fast(systems)
        t_fast.append(time.perf_counter() - t0)
    t_cold = []
    for _ in range(repeats):
        fresh = [structure(i).compile() for i in PRESETS]  # new objects, no content cache: decomposition rebuilt
        describing._DECOMPOSITIONS_BY_CONTENT.clear()
        t0 = time.perf_counter()
        fast(fresh)
        t_cold.append(time.perf_counter() - t0)
    t_ref = []
    for _ in range(3):
        t0 = time.perf_counter()
        reference(systems)
        t_ref.append(time.perf_counter() - t0)
    mf, mc, mr = statistics.median(t_fast), statistics.median(t_cold), statistics.median(t_ref)
    print(f"8 presets x 1000 freqs x n={ORDERS}")
    print(f"vectorised (decomposition cached): median {mf * 1e3:.2f} ms   ratio vs reference {mr / mf:.0f}x")
    print(f"vectorised (decomposition built):  median {mc * 1e3:.2f} ms   ratio vs reference {mr / mc:.0f}x")
    print(f"per-frequency expm reference:      median {mr * 1e3:.0f} ms")


def drag_steps(repeats: int = 301):
    plant, f = stage_plant(), np.logspace(-1, 4, 320)
    times = {"split": [], "whole": []}
    for k in range(repeats):
        for way in times:
            t0 = time.perf_counter()
            c = preset("cglp_pi2d", w_r_rad_s=1317.0 * (1 + 1e-4 * (2 * k + (way == "whole"))))
            if way == "whole":
                s = c.system
                c = dataclasses.replace(c, system=state_space(s.A, s.B, s.C, s.D, s.reset))
            analyze(c, plant, f, 3, with_margins=False)
            times[way].append(time.perf_counter() - t0)
    split, whole = (statistics.median(times[w][20:]) for w in ("split", "whole"))
    print(
        f"ω_r drag step (CgLp-PI²D, 320 freqs, n=1,3): split at the linear tail median {split * 1e3:.2f} ms, "
        f"evaluated whole {whole * 1e3:.2f} ms   ratio {whole / split:.2f}x"
    )


if __name__ == "__main__":
    main()
    drag_steps()
