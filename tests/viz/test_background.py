"""The 3D view started in the background: `resetlab serve` answers before the view runs, /api/viz says so and then
where the view listens; a view whose port is taken reports the one viser took instead."""

import json
import signal
import socket
import subprocess
import sys
import time
import urllib.request

from resetlab.viz import BackgroundStageView


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _get(url: str, timeout_s: float = 5.0) -> tuple[int, bytes]:
    with urllib.request.urlopen(url, timeout=timeout_s) as r:
        return r.status, r.read()


def test_serve_answers_first_and_the_view_follows():
    port, viser_port = _free_port(), _free_port()
    server = subprocess.Popen(
        [sys.executable, "-m", "resetlab.cli", "serve", "--port", str(port), "--viser-port", str(viser_port)],
        stdout=subprocess.PIPE,
        stderr=subprocess.DEVNULL,
        text=True,
    )
    base = f"http://127.0.0.1:{port}"
    try:
        deadline = time.monotonic() + 60
        while True:
            try:
                assert _get(f"{base}/api/health", 1.0)[0] == 200
                break
            except OSError:
                assert time.monotonic() < deadline and server.poll() is None, "the server did not start"
                time.sleep(0.02)
        # the server answers while the view still starts (its warm-up imports alone take a second or more)
        states = [json.loads(_get(f"{base}/api/viz")[1])]
        assert states[0]["status"] == "starting" and states[0]["port"] is None
        while states[-1]["status"] == "starting" and time.monotonic() < deadline:
            time.sleep(0.1)
            status, body = _get(f"{base}/api/viz")
            assert status == 200
            states.append(json.loads(body))
        assert states[-1]["status"] == "running" and states[-1]["port"] == viser_port
        assert {s["status"] for s in states} == {"starting", "running"}
        status, page = _get(f"http://127.0.0.1:{viser_port}/")
        assert status == 200 and b"<html" in page[:2000].lower()
    finally:
        server.send_signal(signal.SIGINT)
        out, _ = server.communicate(timeout=30)
    assert f"3D stage view on http://localhost:{viser_port}/" in out


def test_a_taken_port_is_reported_as_the_one_the_view_took():
    with socket.socket() as taken:
        taken.bind(("127.0.0.1", 0))
        taken.listen()
        port = taken.getsockname()[1]
        background = BackgroundStageView(port=port)
        view = background.start()
        try:
            assert view is not None and background.status == "running"
            assert background.port == view.port != port
            assert _get(f"http://127.0.0.1:{view.port}/")[0] == 200
        finally:
            background.stop()


def test_stopped_while_starting_the_view_does_not_stay():
    stopped = []

    class Stub:
        port = 1

        def stop(self):
            stopped.append(True)

    background = BackgroundStageView(build=lambda host, port: Stub())
    background.stop()  # the server stopped before the view was built
    assert background.start() is None and stopped == [True]
