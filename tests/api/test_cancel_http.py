"""Work that outlives its HTTP client stops: a real server (``resetlab serve`` in a subprocess), a heavy admissible
request whose client closes its socket after 0.3 s, and the server's CPU time, which must stop growing."""

from __future__ import annotations

import json
import os
import socket
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import httpx
import pytest

from resetlab.api import compute
from resetlab.api.schemas import AnalyzeRequest, SimulateRequest


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


PORT = int(os.environ.get("RESETLAB_CANCEL_TEST_PORT") or free_port())
BASE = f"http://127.0.0.1:{PORT}"
# 16 controllers × 60 s of noise at 10 kHz: seconds of CPU, within the budget
HEAVY: dict[str, Any] = {
    "controllers": [{"preset": "cglp_pi2d", "params": {"w_r_rad_s": 1400.0 + k}} for k in range(16)],
    "scenario": {"kind": "noise", "target": "disturbance", "duration_s": 60.0},
    "signals": ["e"],
}


def cpu_s(pid: int) -> float:
    """The process's user + system CPU time (all its threads)."""
    fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


@pytest.fixture(scope="module")
def server() -> Iterator[subprocess.Popen[bytes]]:
    exe = Path(sys.executable).with_name("resetlab")
    proc = subprocess.Popen(
        [str(exe), "serve", "--port", str(PORT), "--no-viser"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
    )
    try:
        for _ in range(300):
            try:
                if httpx.get(f"{BASE}/api/health", timeout=1).status_code == 200:
                    break
            except httpx.HTTPError:
                time.sleep(0.1)
        else:
            raise RuntimeError("the server did not start")
        # warm: the kernels, python-control; a small request of the same kind
        small = HEAVY | {"controllers": HEAVY["controllers"][:1], "scenario": HEAVY["scenario"] | {"duration_s": 1.0}}
        assert httpx.post(f"{BASE}/api/simulate", json=small, timeout=60).status_code == 200
        yield proc
    finally:
        proc.terminate()
        proc.wait(10)


def post_and_leave(path: str, body: dict, after_s: float) -> None:
    """Send a POST on a raw socket and close it after ``after_s``, without reading the answer."""
    data = json.dumps(body).encode()
    head = (
        f"POST {path} HTTP/1.1\r\nHost: 127.0.0.1:{PORT}\r\nContent-Type: application/json\r\n"
        f"Content-Length: {len(data)}\r\n\r\n"
    ).encode()
    with socket.create_connection(("127.0.0.1", PORT)) as s:
        s.sendall(head + data)
        time.sleep(after_s)


def test_the_heavy_request_is_admissible_and_heavy():
    est = compute.simulate_cost(
        SimulateRequest.model_validate(HEAVY), SimulateRequest.model_validate(HEAVY).plant.to_core()
    )
    assert 2.0 < est.work_s < 10.0


def test_a_computation_stops_when_its_client_disconnects(server):
    before = cpu_s(server.pid)
    post_and_leave("/api/simulate", HEAVY, 0.3)
    time.sleep(1.0)  # the computation notices within DISCONNECT_POLL_S and its next chunk
    settled = cpu_s(server.pid)
    time.sleep(2.0)
    after = cpu_s(server.pid)
    assert settled - before > 0.2, "the request did not start computing"
    assert after - settled < 0.3, f"the server went on computing: {after - settled:.2f} s of CPU in 2 s"
    # and it answers at once
    t0 = time.monotonic()
    assert httpx.get(f"{BASE}/api/health", timeout=5).status_code == 200
    assert time.monotonic() - t0 < 1.0


def test_an_analysis_stops_too(server):
    # the response cache sits before /api/analyze: it passes the client's disconnect through
    body: dict[str, Any] = {
        "controllers": [{"preset": p, "params": {"w_r_rad_s": 1500.0}} for p in ("cglp_pi2d", "c_iblpf", "c_lpf")],
        "grid": {"f_min_hz": 0.5, "f_max_hz": 1e4, "points": 3000},
        "harmonics": 99,
        "margins": False,
    }
    assert 2.0 < compute.analyze_cost(AnalyzeRequest.model_validate(body)).work_s < 10.0
    before = cpu_s(server.pid)
    post_and_leave("/api/analyze", body, 0.3)
    time.sleep(1.5)  # a controller's closed loop takes up to ~1 s: the check is between controllers
    settled = cpu_s(server.pid)
    time.sleep(1.5)
    assert settled - before > 0.2, "the request did not start computing"
    assert cpu_s(server.pid) - settled < 0.3, "the server went on computing"
    r = httpx.post(f"{BASE}/api/analyze", json=body | {"grid": body["grid"] | {"points": 50}}, timeout=30)
    assert r.status_code == 200
