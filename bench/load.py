"""Load test: 20 concurrent clients for 30 s posting the analyze request the browser app sends.

Starts `resetlab serve` on a loopback port (without the 3D view) and drives it with wrk (Debian package `wrk`, a C
load generator: a Python client on the same 2 cores would measure itself). The body is the app's default analyze
request (`frontend/src/session/requests.ts`: the eight presets with every parameter at its default from
/api/presets, 320 log-spaced frequencies from 1 mHz to 10 kHz, harmonics <= 3, the fields the app draws in
`include`), or with ``--body full`` the full analysis (1000 points from 0.1 Hz, harmonics <= 9, every field). Phases:
  same     - every request identical (a design viewed by many: answered by the response cache)
  distinct - every request a design no other request has (w_i moved: all eight controllers recomputed in full,
             margins and both closed loops; each wrk thread numbers its requests apart)
  drag     - the app's live request while w_r is dragged (no margins, no closed loops; each request a new w_r: the
             controllers it enters are recomputed, the others come from the per-controller cache)
Prints answers/s, p50/p95 latency and the error count (non-2xx or socket errors).
Goal (distinct): >= 25 answers/s, p95 <= 1.2 s, 0 errors.
Run: .venv/bin/python bench/load.py [--clients 20] [--seconds 30] [--port 8911] [--body app|full] [--phases ...]
"""

import argparse
import json
import re
import shutil
import subprocess
import sys
import tempfile
import time
import urllib.request
from pathlib import Path

APP_FIELDS = [  # requests.ts ANALYSIS_FIELDS
    "gain_scale",
    "df",
    "hosidf",
    "loop",
    "harmonic_loops",
    "loop_phase_deg",
    "margins",
    "closed_loop",
    "closed_loop_disturbance",
]
MOVED = {"distinct": "w_i_rad_s", "drag": "w_r_rad_s"}
WRK = ["wrk", "--timeout", "10s"]


def _get(url: str):
    with urllib.request.urlopen(url, timeout=10.0) as r:
        return json.loads(r.read())


def body(presets: dict, kind: str, phase: str) -> dict:
    """The request of ``phase``: the app's default body (or the full analysis), with the drag flags for ``drag``."""
    params = {name: spec["value"] for name, spec in presets["params"].items()}
    ids = [c["id"] for c in presets["controllers"]]
    controllers = [{"preset": i, "params": dict(params)} for i in ids]
    if kind == "full":
        out = {"controllers": controllers, "grid": {"f_min_hz": 0.1, "f_max_hz": 1e4, "points": 1000}, "harmonics": 9}
    else:
        out = {
            "plant": {"kind": "stage"},
            "controllers": controllers,
            "grid": {"f_min_hz": 1e-3, "f_max_hz": 1e4, "points": 320},
            "harmonics": 3,
            "include": APP_FIELDS,
        }
    if phase == "drag":
        out |= {"closed_loop": False, "margins": False}
    return out


def _lua(parts: list[str], base: float) -> str:
    """wrk script: the body's parts joined by the moved value, base × (1 + 1e-9 (thread × 10^7 + n)) for the n-th
    request of a thread (one part: the same body every time)."""
    pieces = ", ".join("[[" + p + "]]" for p in parts)
    return (
        'wrk.method = "POST"\nwrk.headers["Content-Type"] = "application/json"\n'
        "local threads = 0\n"
        "setup = function(thread)\n  thread:set('id', threads)\n  threads = threads + 1\nend\n"
        f"local parts = {{{pieces}}}\nlocal n = 0\nlocal base = {base!r}\n"
        "request = function()\n  n = n + 1\n"
        "  local v = string.format('%.12g', base * (1 + 1e-9 * (id * 10000000 + n)))\n"
        "  local body = parts[1]\n"
        "  for i = 2, #parts do body = body .. v .. parts[i] end\n"
        "  return wrk.format(nil, nil, nil, body)\nend\n"
        "done = function(summary, latency, requests)\n"
        "  local e = summary.errors\n"
        "  local errors = e.connect + e.read + e.write + e.timeout + e.status\n"
        '  io.write(string.format("RESULT %d %f %f %f %d\\n", summary.requests, summary.duration / 1e6,\n'
        "           latency:percentile(50) / 1e3, latency:percentile(95) / 1e3, errors))\nend\n"
    )


def phase(url: str, presets: dict, kind: str, name: str, clients: int, seconds: float) -> None:
    b = body(presets, kind, name)
    moved = MOVED.get(name)
    base = 1.0
    if moved is not None:
        base = presets["params"][moved]["value"]
        for c in b["controllers"]:
            c["params"][moved] = "__V__"
    with tempfile.NamedTemporaryFile("w", suffix=".lua", delete=False) as f:
        f.write(_lua(json.dumps(b).split('"__V__"'), base))
    try:
        out = subprocess.run(
            [*WRK, f"-t{min(2, clients)}", f"-c{clients}", f"-d{int(seconds)}s", "-s", f.name, f"{url}/api/analyze"],
            capture_output=True,
            text=True,
            check=True,
        ).stdout
    finally:
        Path(f.name).unlink()
    n, dur, p50, p95, errors = re.search(r"RESULT (\S+) (\S+) (\S+) (\S+) (\S+)", out).groups()
    n, dur = int(n), float(dur)
    print(
        f"{name:8s}: {n} answers in {dur:.1f} s = {n / dur:.1f}/s, p50 {float(p50):.0f} ms, p95 {float(p95):.0f} ms, "
        f"errors {int(errors)}",
        flush=True,
    )


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--clients", type=int, default=20)
    ap.add_argument("--seconds", type=float, default=30.0)
    ap.add_argument("--port", type=int, default=8911)
    ap.add_argument("--body", choices=["app", "full"], default="app")
    ap.add_argument("--analysis-workers", type=int, default=2, help="resetlab serve's worker processes")
    ap.add_argument("--phases", nargs="+", choices=["same", "distinct", "drag"], default=["same", "distinct", "drag"])
    args = ap.parse_args()
    if shutil.which("wrk") is None:
        sys.exit("bench/load.py needs wrk: apt-get install -y wrk")
    url = f"http://127.0.0.1:{args.port}"
    serve = ["serve", "--port", str(args.port), "--no-viser", "--analysis-workers", str(args.analysis_workers)]
    server = subprocess.Popen([sys.executable, "-m", "resetlab", *serve], stdout=subprocess.DEVNULL)
    try:
        for _ in range(600):  # the workers answer once started
            try:
                if _get(url + "/api/health")["analysis_workers"] == args.analysis_workers:
                    break
            except OSError:
                pass
            time.sleep(0.1)
        presets = _get(url + "/api/presets")
        warm = json.dumps(body(presets, args.body, "same")).encode()
        urllib.request.urlopen(
            urllib.request.Request(url + "/api/analyze", data=warm, headers={"Content-Type": "application/json"}),
            timeout=60,
        ).read()
        what = "the app's analyze body" if args.body == "app" else "the full analysis (8 x 1000 points, n <= 9)"
        print(f"{args.clients} clients, {args.seconds:g} s per phase, {what}", flush=True)
        for name in args.phases:
            phase(url, presets, args.body, name, args.clients, args.seconds)
    finally:
        server.terminate()
        server.wait(10)


if __name__ == "__main__":
    main()
