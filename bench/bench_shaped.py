"""Benchmark of the shaped reset (a script, not a test).

1. The cost of a trigger in the describing functions: the eight presets × 1000 log-spaced frequencies
   (0.1 Hz–10 kHz) × n = 1, 3, …, 9, each without a trigger and with a first-order lead trigger (3 Hz / 300 Hz),
   interleaved in this process, caches cleared each time; medians and their ratio. Goal: ≤ 3×.
   The same for one full analysis as the app asks for it (8 presets, 320 points, 9 harmonics, margins and closed
   loop on the stage model).
2. Accuracy: the shaped DF/HOSIDF against the FFT of an exact open-loop simulation (tests/core/test_shaped.py's
   ``exact_harmonics``) for a Clegg integrator, a partial-reset FORE (γ = 0.3) and a 2-state reset block, each with
   a lead and a lag trigger, at 5, 40 and 300 Hz, n = 1, 3, 5, 7: the largest relative error per case.
3. Resets per period of PI(CI)D in closed loop (the simulated check) at 5, 10, 20 Hz without a trigger and with the
   lead and a second-order low-pass (15 Hz) trigger, and the deviation of the prediction.
Run: .venv/bin/python bench/bench_shaped.py [--repeats 21]
"""

import argparse
import statistics
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests" / "core"))

from test_shaped import BLOCKS, LAG, LEAD, exact_harmonics  # the exact simulation of the tests

import resetlab as rl
from resetlab.core import closedloop, describing
from resetlab.core.analysis import analyze
from resetlab.core.describing import hosidf_w
from resetlab.core.plants import stage_plant
from resetlab.core.presets import PRESETS

ORDERS = [1, 3, 5, 7, 9]
W_GRID = 2 * np.pi * np.logspace(-1, 4, 1000)
TAU = 2 * np.pi
TRIGGER = rl.tf([1 / (TAU * 3), 1], [1 / (TAU * 300), 1])
LOWPASS = rl.tf([(TAU * 15) ** 2], [1, 1.4 * TAU * 15, (TAU * 15) ** 2])


def _describing(systems):
    describing.clear_caches()
    for s in systems:
        hosidf_w(s, W_GRID, ORDERS)


def _analysis(controllers, plant, f):
    describing.clear_caches()
    for c in controllers:
        analyze(c, plant, f, harmonics=9, with_closed_loop=True, with_margins=True)


def cost(repeats: int) -> None:
    plain = [rl.preset(p) for p in PRESETS]
    shaped = [rl.preset(p, reset_trigger=TRIGGER) for p in PRESETS]
    plant = stage_plant()
    f = np.logspace(0, 3.3, 320)
    for label, run, args in (
        ("DF/HOSIDF, 8 presets x 1000 points x 5 orders", _describing, lambda cs: ([c.system for c in cs],)),
        ("full analysis, 8 presets x 320 points, 9 harmonics", _analysis, lambda cs: (cs, plant, f)),
    ):
        run(*args(plain))
        run(*args(shaped))  # warm: compile, imports
        a, b = [], []
        for _ in range(repeats):
            t = time.perf_counter()
            run(*args(plain))
            a.append(time.perf_counter() - t)
            t = time.perf_counter()
            run(*args(shaped))
            b.append(time.perf_counter() - t)
        ma, mb = statistics.median(a), statistics.median(b)
        print(f"{label}: untriggered {ma * 1e3:.1f} ms, triggered {mb * 1e3:.1f} ms, ratio {mb / ma:.2f}")


def accuracy() -> None:
    for bn, block in BLOCKS.items():
        for tn, trig in (("lead", LEAD), ("lag", LAG)):
            c = rl.blocks(block, reset_trigger=trig)
            worst = 0.0
            for f in (5.0, 40.0, 300.0):
                ex = exact_harmonics(c.system, f, [1, 3, 5, 7])
                G = rl.hosidf(c, [f], [1, 3, 5, 7])[:, 0]
                worst = max(worst, float(np.max(np.abs(G - ex) / np.abs(ex))))
            print(f"accuracy {bn:>12} + {tn:<4} trigger: max relative error {worst:.1e}")


def closed_loop() -> None:
    plant = stage_plant()
    f = [5.0, 10.0, 20.0]
    for label, trig in (("no trigger", None), ("lead 3/300 Hz", TRIGGER), ("low-pass 15 Hz (2nd order)", LOWPASS)):
        c = rl.preset("picid", reset_trigger=trig)
        pts = closedloop.check(c, plant, f)
        pred = closedloop.closed_loop(c, plant, f)
        cells = [
            f"{p.freq_hz:.0f} Hz: {p.resets_per_period:.2f} resets/period (predicted {r:.0f}), peak "
            f"{p.simulated_peak * 1e3:.2f} / predicted {p.predicted_peak * 1e3:.2f} (x1e-3), {p.deviation_db:+.2f} dB"
            for p, r in zip(pts, pred.resets_per_period, strict=True)
        ]
        print(f"picid, {label}:\n  " + "\n  ".join(cells))


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeats", type=int, default=21)
    args = ap.parse_args()
    cost(args.repeats)
    accuracy()
    closed_loop()


if __name__ == "__main__":
    main()
