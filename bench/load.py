"""Load test: 20 concurrent clients for 30 s posting `analyze` of the eight presets (1000 points, n <= 9).

Starts `resetlab serve` on a loopback port and drives it with wrk (Debian package `wrk`, a C load generator:
a Python client on the same 2 cores would measure itself). Two phases:
  same - every request identical (a design viewed by many: served by the response cache)
  drag - every request moves w_r (a user dragging: CgLp-PI²D is recomputed, the other seven come from the
         per-controller cache)
Prints requests/s, p50/p95 latency and the error count (non-2xx or socket errors). Goal: p95 <= 100 ms, 0 errors.
Run: .venv/bin/python bench/load.py [--clients 20] [--seconds 30]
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

IDS = ["pid", "pi2d", "picid", "c_iblpf", "c_ibhpf", "c_lpf", "c_hpf", "cglp_pi2d"]


def _lua_all(parts: list[str], moving: bool) -> str:
    pieces = ", ".join("[[" + p + "]]" for p in parts)
    return (
        'wrk.method = "POST"\nwrk.headers["Content-Type"] = "application/json"\n'
        f"local parts = {{{pieces}}}\nlocal n = 0\n"
        "request = function()\n  n = n + 1\n"
        f"  local w_r = {'true' if moving else 'false'} and (1000.0 + (n % 50000) * 0.01) or 1317.0\n"
        '  local v = string.format("%.4f", w_r)\n  local body = parts[1]\n'
        "  for i = 2, #parts do body = body .. v .. parts[i] end\n"
        "  return wrk.format(nil, nil, nil, body)\nend\n"
        "done = function(summary, latency, requests)\n"
        "  local e = summary.errors\n"
        "  local errors = e.connect + e.read + e.write + e.timeout + e.status\n"
        '  io.write(string.format("RESULT %d %f %f %f %d\\n", summary.requests, summary.duration / 1e6,\n'
        "           latency:percentile(50) / 1e3, latency:percentile(95) / 1e3, errors))\nend\n"
    )


def phase(url: str, clients: int, seconds: float, moving: bool):
    with tempfile.NamedTemporaryFile("w", suffix=".lua", delete=False) as f:
        f.write(
            _lua_all(
                json.dumps(
                    {
                        "controllers": [{"preset": p, "params": {"w_r_rad_s": "__WR__"}} for p in IDS],
                        "grid": {"f_min_hz": 0.1, "f_max_hz": 1e4, "points": 1000},
                        "harmonics": 9,
                    }
                ).split('"__WR__"'),
                moving,
            )
        )
    out = subprocess.run(
        [
            "wrk",
            f"-t{min(2, clients)}",
            f"-c{clients}",
            f"-d{int(seconds)}s",
            "--timeout",
            "10s",
            "-s",
            f.name,
            url + "/api/analyze",
        ],
        capture_output=True,
        text=True,
        check=True,
    ).stdout
    Path(f.name).unlink()
    n, dur, p50, p95, errors = re.search(r"RESULT (\S+) (\S+) (\S+) (\S+) (\S+)", out).groups()
    n, dur = int(n), float(dur)
    print(
        f"{'drag' if moving else 'same'}: {n} requests in {dur:.1f} s = {n / dur:.1f} req/s, "
        f"p50 {float(p50):.1f} ms, p95 {float(p95):.1f} ms, errors {int(errors)}"
    )


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--clients", type=int, default=20)
    ap.add_argument("--seconds", type=float, default=30.0)
    ap.add_argument("--port", type=int, default=8911)
    args = ap.parse_args()
    if shutil.which("wrk") is None:
        sys.exit("bench/load.py needs wrk: apt-get install -y wrk")
    url = f"http://127.0.0.1:{args.port}"
    server = subprocess.Popen(
        [sys.executable, "-m", "resetlab", "serve", "--port", str(args.port)], stdout=subprocess.DEVNULL
    )
    try:
        for _ in range(300):
            try:
                urllib.request.urlopen(url + "/api/health", timeout=1.0)
                break
            except OSError:
                time.sleep(0.1)
        warm = json.dumps(
            {
                "controllers": [{"preset": p, "params": {"w_r_rad_s": 1317.0}} for p in IDS],
                "grid": {"f_min_hz": 0.1, "f_max_hz": 1e4, "points": 1000},
                "harmonics": 9,
            }
        ).encode()
        urllib.request.urlopen(
            urllib.request.Request(url + "/api/analyze", data=warm, headers={"Content-Type": "application/json"}),
            timeout=60,
        )
        print(f"{args.clients} clients, {args.seconds:g} s per phase, analyze of 8 presets x 1000 points, n <= 9")
        phase(url, args.clients, args.seconds, moving=False)
        phase(url, args.clients, args.seconds, moving=True)
    finally:
        server.terminate()
        server.wait(10)


if __name__ == "__main__":
    main()
