"""Benchmark: DF/HOSIDF of the eight presets × 1000 log-spaced frequencies (0.1 Hz–10 kHz) × n = 1, 3, …, 9.

Prints the median time of the vectorised kernel and its ratio against the per-frequency expm transcription
(``hosidf_reference``) run in the same process. Goal: ≤ 10 ms and ≥ 150×.
Run: .venv/bin/python bench/bench_describing.py
"""

import statistics
import time

import numpy as np

from resetlab.core import describing
from resetlab.core.describing import hosidf_reference, hosidf_w
from resetlab.core.presets import PRESETS, all_presets, structure

ORDERS = [1, 3, 5, 7, 9]
W = 2 * np.pi * np.logspace(-1, 4, 1000)


def fast(systems):
    describing._RESPONSES.clear()  # the grid responses are computed, not looked up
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
        describing._SPECTRA.clear()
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


if __name__ == "__main__":
    main()
