"""Start-up times as ratios against `python -c "import numpy, scipy.linalg, numba"` measured in the same run.

Each figure is a whole process's wall time, measured alternately with the baseline (A B A B ...) so that a machine
whose speed drifts moves both; the ratio is taken pair by pair and its median printed, with the medians of the
times. Figures: `import resetlab`, `resetlab --help`, and the time from spawning `resetlab serve` (with
`--no-viser`, and with the 3D view) until `/api/health` answers, polled every 20 ms from this process; the server
is killed once it answers. With the 3D view, also until `/api/viz` says the view runs.
Run: .venv/bin/python bench/bench_startup.py [--runs 7] [--port 8831] [--viser-port 8832]
     .venv/bin/python bench/bench_startup.py --once health | health-viser   (one start, for an outside timer)
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import time
import urllib.request
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PY = sys.executable
RESETLAB = str(Path(PY).with_name("resetlab"))
BASELINE = [PY, "-c", "import numpy, scipy.linalg, numba"]


def _run_s(cmd: list[str]) -> float:
    t0 = time.perf_counter()
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, cwd=ROOT)
    return time.perf_counter() - t0


def _get(url: str) -> bytes | None:
    try:
        with urllib.request.urlopen(url, timeout=2) as r:
            return r.read() if r.status == 200 else None
    except OSError:
        return None


def serve_s(port: int, viser_port: int, viser: bool, wait_for_view: bool = True) -> tuple[float, float | None]:
    """Seconds from spawning the server to its first /api/health answer (and, with the view, until it runs)."""
    flags = [] if viser else ["--no-viser"]
    cmd = [RESETLAB, "serve", "--port", str(port), "--viser-port", str(viser_port), *flags]
    t0 = time.perf_counter()
    server = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, cwd=ROOT)
    try:
        while _get(f"http://127.0.0.1:{port}/api/health") is None:
            if server.poll() is not None or time.perf_counter() - t0 > 120:
                raise SystemExit(f"the server did not answer: {' '.join(cmd)}")
            time.sleep(0.02)
        health = time.perf_counter() - t0
        view = None
        while viser and wait_for_view and view is None and time.perf_counter() - t0 < 120:
            state = _get(f"http://127.0.0.1:{port}/api/viz")
            if state is not None and json.loads(state)["status"] in ("running", "failed"):
                view = time.perf_counter() - t0
            else:
                time.sleep(0.02)
        return health, view
    finally:
        server.kill()
        server.wait()


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--runs", type=int, default=7)
    ap.add_argument("--port", type=int, default=8831)
    ap.add_argument("--viser-port", type=int, default=8832)
    ap.add_argument(
        "--once",
        choices=["health", "health-viser"],
        help="only spawn the server (without or with the 3D view), wait for /api/health and exit: a command for an "
        "outside timer (e.g. /usr/bin/time), whose time is this one's start-up plus the server's",
    )
    args = ap.parse_args()
    if args.once:
        health, _ = serve_s(args.port, args.viser_port, args.once == "health-viser", wait_for_view=False)
        print(f"{health:.3f}")
        return
    figures = {
        "import resetlab": lambda: (_run_s([PY, "-c", "import resetlab"]), None),
        "resetlab --help": lambda: (_run_s([RESETLAB, "--help"]), None),
        "/api/health after `resetlab serve --no-viser` starts": lambda: serve_s(args.port, args.viser_port, False),
        "/api/health after `resetlab serve` starts": lambda: serve_s(args.port, args.viser_port, True),
    }
    _run_s(BASELINE)  # warm the file cache
    rows = []
    for label, measure in figures.items():
        measure()  # not counted
        pairs = []
        for _ in range(args.runs):
            a, view = measure()
            pairs.append((a, _run_s(BASELINE), view))
        a_s = statistics.median(p[0] for p in pairs)
        b_s = statistics.median(p[1] for p in pairs)
        ratio = statistics.median(p[0] / p[1] for p in pairs)
        views = [p[2] for p in pairs if p[2] is not None]
        rows.append((label, a_s, b_s, ratio, statistics.median(views) if views else None))
    print(f"medians of {args.runs} runs, each paired with one of the baseline (numpy + scipy.linalg + numba)")
    print("| what | time (s) | baseline (s) | ratio (pair by pair) |")
    print("|---|---|---|---|")
    for label, a_s, b_s, ratio, view in rows:
        print(f"| {label} | {a_s:.2f} | {b_s:.2f} | {ratio:.2f} |")
        if view is not None:
            print(f"| … until /api/viz says the 3D view runs | {view:.2f} | | |")


if __name__ == "__main__":
    main()
