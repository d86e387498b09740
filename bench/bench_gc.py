"""Benchmark: the cyclic garbage collector's full-collection pause in a server process, with and without gc.freeze().

`resetlab serve` calls gc.freeze() once the app is built: what is loaded by then (numpy, scipy, python-control,
numba, FastAPI, pydantic, viser, the app) is never garbage, yet a full collection walks all of it, and such a pause
lands in the middle of a drag's analyses. This loads the same modules, runs live ω_r analyses as the socket does,
records the full collections that come by themselves, and times gc.collect() (median of 7), first as a fresh server
does, then frozen (the analyses of the second drag fill the caches further), in the same process.
Run: .venv/bin/python bench/bench_gc.py
"""

import gc
import statistics
import time

import resetlab.viz  # noqa: F401  (the 3D view's modules are loaded by `serve` too)
from resetlab.api import create_app
from resetlab.api.compute import Computations
from resetlab.api.schemas import AnalyzeRequest
from resetlab.api.serialize import dumps

N = 800
COMPUTATIONS = Computations()


def body(w_r_rad_s: float) -> dict:
    return {
        "plant": {"kind": "stage"},
        "controllers": [{"preset": "cglp_pi2d", "params": {"w_r_rad_s": w_r_rad_s}}],
        "grid": {"f_min_hz": 1e-3, "f_max_hz": 1e4, "points": 320},
        "harmonics": 3,
        "closed_loop": False,
        "margins": False,
    }


def drag(start: float) -> list[float]:
    """N live analyses, each a new ω_r (ms each)."""
    times = []
    for k in range(N):
        t = time.perf_counter()
        dumps(COMPUTATIONS.analyze(AnalyzeRequest.model_validate(body(start * (1 + 0.0007 * k)))))
        times.append((time.perf_counter() - t) * 1e3)
    return times


def full_collection_ms() -> float:
    times = []
    for _ in range(7):
        t = time.perf_counter()
        gc.collect()
        times.append((time.perf_counter() - t) * 1e3)
    return statistics.median(times)


def pauses(during) -> tuple[list[float], list[float]]:
    """Run `during()`; the gen-2 (full) collection pauses it had (ms) and its result."""
    started: dict[str, float] = {}
    out: list[float] = []

    def watch(phase, info):
        if info["generation"] != 2:
            return
        if phase == "start":
            started["t"] = time.perf_counter()
        else:
            out.append((time.perf_counter() - started["t"]) * 1e3)

    gc.callbacks.append(watch)
    try:
        result = during()
    finally:
        gc.callbacks.remove(watch)
    return out, result


def main() -> None:
    create_app()
    # as a fresh server: the caches fill while the user drags (objects that survive, so full collections come)
    plain_pauses, plain_times = pauses(lambda: drag(1300.0))
    plain_ms = full_collection_ms()
    tracked = len(gc.get_objects())
    gc.freeze()
    frozen_pauses, frozen_times = pauses(lambda: drag(2100.0))
    frozen_ms = full_collection_ms()
    print(f"tracked objects: {tracked:,} ({gc.get_freeze_count():,} frozen)")
    print(f"full collection (gc.collect(), median of 7): {plain_ms:.1f} ms, frozen {frozen_ms:.2f} ms")
    for name, p, t in (("not frozen", plain_pauses, plain_times), ("frozen", frozen_pauses, frozen_times)):
        t = sorted(t)
        print(
            f"{N} live analyses, {name}: {len(p)} full collections "
            f"({', '.join(f'{x:.1f}' for x in p) or '-'} ms); analysis p50 {t[N // 2]:.2f} ms, max {t[-1]:.1f} ms"
        )


if __name__ == "__main__":
    main()
