"""/api/live's work off the event loop, on a real server: HTTP answers while sockets keep analyses in flight, and a
socket that closes stops its work (the pool's threads are free again at once)."""

import json
import socket
import threading
import time
import urllib.request
from collections.abc import Iterator

import pytest
import uvicorn
from websockets.sync.client import connect
from websockets.sync.connection import Connection

from resetlab.api import create_app, deps, live
from resetlab.api.compute import Computations
from resetlab.core import cancel

HELD_S = 30.0  # a held analysis left alone runs this long


class HeldAnalyses(Computations):
    """The real computations, except analyses of PI²D: those run (checking for cancellation every 10 ms) until the
    test releases them, cancellation stops them, or HELD_S has passed."""

    def __init__(self):
        super().__init__()
        self.release = threading.Event()
        self.started = threading.Semaphore(0)
        self.lock = threading.Lock()
        self.running = 0
        self.cancelled = 0

    def analyze(self, req):
        if req.controllers[0].preset != "pi2d":
            return super().analyze(req)
        with self.lock:
            self.running += 1
        self.started.release()
        try:
            deadline = time.monotonic() + HELD_S
            while not self.release.wait(0.01) and time.monotonic() < deadline:
                cancel.check()
            return {"held": True}
        except cancel.Cancelled:
            with self.lock:
                self.cancelled += 1
            raise
        finally:
            with self.lock:
                self.running -= 1


@pytest.fixture(scope="module")
def server() -> Iterator[tuple[str, dict]]:
    """A uvicorn server of the app (the options ``resetlab serve`` uses) in a thread; the dict's ``held`` is the
    HeldAnalyses the app uses, replaced for each test."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    app = create_app(static_dir=None)
    state: dict = {"held": HeldAnalyses(), "settings": deps.Settings(live_max_pending=live.LIVE_WORKERS + 8)}
    app.dependency_overrides[deps.computations] = lambda: state["held"]
    app.dependency_overrides[deps.settings] = lambda: state["settings"]
    config = uvicorn.Config(app, host="127.0.0.1", port=port, log_level="error", **live.UVICORN_OPTIONS)
    srv = uvicorn.Server(config)
    thread = threading.Thread(target=srv.run, daemon=True)
    thread.start()
    deadline = time.monotonic() + 30
    while not srv.started and time.monotonic() < deadline:
        time.sleep(0.05)
    yield f"127.0.0.1:{port}", state
    srv.should_exit = True
    thread.join(10)


@pytest.fixture
def held(server) -> Iterator[HeldAnalyses]:
    _, state = server
    state["held"] = fresh = HeldAnalyses()
    yield fresh
    fresh.release.set()
    deadline = time.monotonic() + 10
    while fresh.running and time.monotonic() < deadline:
        time.sleep(0.02)


HELD = {
    "controllers": [{"preset": "pi2d"}],
    "grid": {"f_min_hz": 1.0, "f_max_hz": 1000.0, "points": 40},
    "margins": False,
    "closed_loop": False,
}
REAL = HELD | {"controllers": [{"preset": "cglp_pi2d"}], "harmonics": 3}


def send(ws: Connection, msg_id: int, body: dict) -> None:
    ws.send(json.dumps({"id": msg_id, "path": "analyze", "body": body}))


def get(host: str, path: str, timeout_s: float) -> int:
    with urllib.request.urlopen(f"http://{host}{path}", timeout=timeout_s) as r:
        r.read()
        return r.status


def test_http_answers_while_sockets_keep_analyses_in_flight(server, held):
    """Six sockets with eight held analyses each (48: more than the threads HTTP routes run in): the pool's threads
    all compute, the rest wait for them, and both an async route (/api/health) and one that runs in HTTP's thread
    pool (/api/presets) answer meanwhile: neither could while an analysis held the event loop or HTTP's threads."""
    host, _ = server
    sockets = [connect(f"ws://{host}/api/live") for _ in range(6)]
    try:
        for k, ws in enumerate(sockets):
            for i in range(8):
                send(ws, 8 * k + i, HELD)
        for _ in range(live.LIVE_WORKERS):
            assert held.started.acquire(timeout=10)
        assert get(host, "/api/health", 5.0) == 200
        assert get(host, "/api/presets", 5.0) == 200
        assert held.running == live.LIVE_WORKERS and not held.release.is_set()  # all still held
        held.release.set()  # the 48 answer at once, and a new socket's analysis after them
        with connect(f"ws://{host}/api/live") as fresh:
            send(fresh, 1, REAL)
            assert json.loads(fresh.recv(timeout=20))["status"] == 200
    finally:
        for ws in sockets:
            ws.close()


def test_a_closed_socket_stops_its_work(server, held):
    """A socket fills every thread of the pool with analyses that would run 30 s and queues three more, then
    closes: the running ones stop at their next check, the queued ones never start, and the next client's
    analysis is answered at once."""
    host, _ = server
    n = live.LIVE_WORKERS
    with connect(f"ws://{host}/api/live") as ws:
        for i in range(n + 3):
            send(ws, i, HELD)
        for _ in range(n):
            assert held.started.acquire(timeout=10)
    deadline = time.monotonic() + 5
    while held.cancelled < n and time.monotonic() < deadline:
        time.sleep(0.02)
    assert held.cancelled == n and held.running == 0
    time.sleep(0.3)
    assert not held.started.acquire(blocking=False)  # the three queued ones never ran
    with connect(f"ws://{host}/api/live") as ws:
        started = time.monotonic()
        send(ws, 1, REAL)
        reply = json.loads(ws.recv(timeout=10))
        assert reply["status"] == 200 and time.monotonic() - started < 5


def test_an_answered_request_no_longer_counts(server, held):
    """With one request allowed at a time, the next one sent the moment an answer arrives is computed (the answer
    being sent is not a request in the pool)."""
    host, state = server
    state["settings"] = deps.Settings(live_max_pending=1)
    try:
        with connect(f"ws://{host}/api/live") as ws:
            for i in range(30):
                send(ws, i, REAL)
                reply = json.loads(ws.recv(timeout=10))
                assert (reply["id"], reply["status"]) == (i, 200)
    finally:
        state["settings"] = deps.Settings(live_max_pending=live.LIVE_WORKERS + 8)


def test_a_large_message_is_parsed_in_the_pool_and_refused_with_its_id(server, held):
    host, state = server
    freq_hz = [round(1.0 + 0.0123457 * k, 7) for k in range(6000)]  # ≈ 70 KB: parsed in the pool
    large = {"controllers": [{"preset": "pid"}], "freq_hz": freq_hz, "margins": False, "closed_loop": False}
    assert len(json.dumps(large)) > live.PARSE_HERE_BYTES
    state["settings"] = deps.Settings(live_max_pending=1)
    try:
        with connect(f"ws://{host}/api/live", max_size=None) as ws:
            send(ws, 7, large)
            reply = json.loads(ws.recv(timeout=20))
            assert (reply["id"], reply["status"]) == (7, 200) and len(reply["body"]["freq_hz"]) == 6000
            send(ws, 8, HELD)
            assert held.started.acquire(timeout=10)
            send(ws, 9, large)  # over the limit: refused without being parsed, its id read off its start
            reply = json.loads(ws.recv(timeout=10))
            assert (reply["id"], reply["status"]) == (9, 429)
            held.release.set()
            assert json.loads(ws.recv(timeout=10))["id"] == 8
            ws.send('{"id": 10, "path": "analyze", "body": ' + json.dumps(large)[:-1])  # not JSON, found in the pool
            reply = json.loads(ws.recv(timeout=10))
            assert (reply["id"], reply["status"]) == (None, 400) and "not JSON" in reply["detail"][0]["msg"]
    finally:
        state["settings"] = deps.Settings(live_max_pending=live.LIVE_WORKERS + 8)
