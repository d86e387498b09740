"""Benchmarks of the closed-loop simulator (a script, not a test).

1. One 60 s run (PID on the stage, 10 kHz, 600 000 samples): compiled kernel vs python-control's
   ``forced_response`` on the same linear discrete loop, in the same process. Goal: >= 100x.
2. The vibration matrix of the paper (8 presets x {reference, disturbance} x {0.5, 10, 20 Hz} x 60 s
   = 48 runs; with quantisation the matrix runs twice, 96 runs). Goal: <= 3 s. JIT compile reported separately.
Run: .venv/bin/python bench/bench_simulate.py
"""

import statistics
import sys
import time
from pathlib import Path

import control
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests" / "core"))

from test_discrete import _python_control_loop  # the same loop, assembled with python-control

from resetlab.core import loop
from resetlab.core.plants import stage_plant
from resetlab.core.presets import preset
from resetlab.core.simulate import Scenario, simulate
from resetlab.core.table1 import vibration_table


def main():
    t0 = time.perf_counter()
    import resetlab.core.simulate as S  # timed: the first import and call load or compile the kernel

    plant = stage_plant()
    simulate([preset("pid")], plant, Scenario("step", duration_s=0.01))  # first call: JIT compile or cache load
    t_jit = time.perf_counter() - t0
    sc = Scenario("sine", "reference", 1.0, 10.0, duration_s=60.0)
    dcs = [S.discretise_controller(loop.scaled_system(preset("pid"), plant)[0], 10_000.0)]
    dp = S.discretise_plant(plant, 10_000.0)
    ref, dist, noise, limit = S._scenario_arrays([sc], 10_000.0, 0.0, 0)
    kernel, ours = [], []
    for _ in range(7):
        t = time.perf_counter()
        S.run_kernel(dcs, dp, np.zeros(1, np.int64), ref, dist, noise, 0.0, limit, 10_000, True)
        kernel.append(time.perf_counter() - t)
        t = time.perf_counter()
        simulate([preset("pid")], plant, sc, max_points=None)
        ours.append(time.perf_counter() - t)
    sys_pid, _ = loop.scaled_system(preset("pid"), plant)
    S_loop = _python_control_loop(sys_pid, plant, 10_000.0)
    r = sc.signal(10_000.0)
    tt = np.arange(r.size) / 10_000.0
    theirs = []
    for _ in range(3):
        t = time.perf_counter()
        control.forced_response(S_loop, T=tt, U=r)
        theirs.append(time.perf_counter() - t)
    mk, mo, mt = statistics.median(kernel), statistics.median(ours), statistics.median(theirs)
    print(f"first call (JIT compile / cache load): {t_jit:.2f} s")
    print(f"60 s run, 600k samples: python-control forced_response median {mt * 1e3:.0f} ms")
    print(f"  kernel run (e, y, u stored) median {mk * 1e3:.1f} ms   ratio {mt / mk:.0f}x")
    print(f"  whole simulate() incl. metrics, Welch PSD, decimation median {mo * 1e3:.1f} ms   ratio {mt / mo:.0f}x")
    mats = []
    for _ in range(5):
        t = time.perf_counter()
        vibration_table()
        mats.append(time.perf_counter() - t)
    mq = []
    for _ in range(3):
        t = time.perf_counter()
        vibration_table(quantization_um=0.1)
        mq.append(time.perf_counter() - t)
    print(f"vibration matrix, 48 runs x 60 s (2 threads): median {statistics.median(mats):.2f} s")
    print(f"vibration matrix with quantisation, 96 runs x 60 s (2 threads): median {statistics.median(mq):.2f} s")


if __name__ == "__main__":
    main()
