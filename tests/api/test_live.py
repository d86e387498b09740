"""/api/live: the analyze and simulate routes over one WebSocket (what the browser uses while dragging)."""

import json
import re
import threading
from collections.abc import Iterator
from contextlib import contextmanager

import pytest
from fastapi.testclient import TestClient

from resetlab.api import deps
from resetlab.api.compute import Computations

ANALYZE = {
    "controllers": [{"preset": "cglp_pi2d"}, {"preset": "pid"}],
    "grid": {"f_min_hz": 1.0, "f_max_hz": 1000.0, "points": 40},
    "harmonics": 3,
}
SIMULATE = {
    "controllers": [{"preset": "cglp_pi2d"}],
    "scenario": {"kind": "step", "duration_s": 0.02},
    "max_points": 50,
}


def ask(ws, msg_id, path, body):
    ws.send_text(json.dumps({"id": msg_id, "path": path, "body": body}))
    return json.loads(ws.receive_text())


def test_answers_are_the_routes_answers(client):
    with client.websocket_connect("/api/live") as ws:
        for msg_id, (path, body) in enumerate([("analyze", ANALYZE), ("simulate", SIMULATE)]):
            reply = ask(ws, msg_id, path, body)
            assert reply["id"] == msg_id and reply["status"] == 200 and reply["server_ms"] > 0
            assert reply["body"] == client.post(f"/api/{path}", json=body).json()


LIVE_ANALYZE = ANALYZE | {"margins": False, "closed_loop": False}  # a drag step's


@contextmanager
def overridden_by(client, dependency, function) -> Iterator[None]:
    """The app of ``client`` with ``dependency`` replaced by ``function``."""
    client.app.dependency_overrides[dependency] = function
    try:
        yield
    finally:
        del client.app.dependency_overrides[dependency]


def overridden(client, dependency, value):
    """The app of ``client`` with ``dependency`` answering ``value``."""
    return overridden_by(client, dependency, lambda: value)


class ThreadRecording(Computations):
    """The real computations, noting the thread each ran in."""

    def __init__(self):
        super().__init__()
        self.threads: list[str] = []

    def analyze(self, req):
        self.threads.append(threading.current_thread().name)
        return super().analyze(req)

    def simulate(self, req):
        self.threads.append(threading.current_thread().name)
        return super().simulate(req)


def test_every_request_computes_in_the_socket_pool(client):
    """A drag step's small analysis too: nothing is computed on the event loop's thread."""
    recording = ThreadRecording()
    loop_threads: set[str] = set()

    async def loop_thread():
        loop_threads.add(threading.current_thread().name)
        return recording

    requests = [("analyze", LIVE_ANALYZE), ("analyze", ANALYZE), ("simulate", SIMULATE)]
    with overridden_by(client, deps.computations, loop_thread), client.websocket_connect("/api/live") as ws:
        replies = [ask(ws, msg_id, path, body) for msg_id, (path, body) in enumerate(requests)]
    assert len(recording.threads) == 3 and all(t.startswith("resetlab-live") for t in recording.threads)
    for reply, (path, body) in zip(replies, requests, strict=True):
        assert reply["status"] == 200 and reply["body"] == client.post(f"/api/{path}", json=body).json()
    assert loop_threads and not loop_threads & set(recording.threads)


@pytest.mark.parametrize(
    "path, body",
    [
        ("analyze", {"controllers": [{"preset": "pid", "params": {"k_p": -1}}], "freq_hz": [1]}),
        (
            "analyze",
            {
                "plant": {"kind": "tf", "num": [1, 2, 3], "den": [1, 1]},
                "controllers": [{"preset": "pid"}],
                "freq_hz": [1],
            },
        ),
        ("analyze", {"controllers": [{"preset": "pid"}], "freq_hz": [1], "harmonics": 4}),
        ("simulate", {"controllers": [{"preset": "pid"}], "scenario": {"kind": "sine", "duration_s": -1}}),
        ("simulate", {"scenario": {"kind": "step"}}),
    ],
)
def test_refusals_are_the_routes_422(client, path, body):
    http = client.post(f"/api/{path}", json=body)
    assert http.status_code == 422
    with client.websocket_connect("/api/live") as ws:
        reply = ask(ws, 5, path, body)
    assert reply == {"id": 5, "status": 422, "detail": http.json()["detail"]}


def test_bad_messages_are_refused_and_the_socket_keeps_working(client):
    with client.websocket_connect("/api/live") as ws:
        ws.send_text("{not json")
        assert json.loads(ws.receive_text()) | {"detail": None} == {"id": None, "status": 400, "detail": None}
        for message, status, loc in [
            ([1, 2], 400, ["message"]),
            ({"id": True, "path": "analyze"}, 400, ["message", "id"]),
            ({"id": 3, "path": "table", "body": {}}, 404, ["message", "path"]),
        ]:
            ws.send_text(json.dumps(message))
            reply = json.loads(ws.receive_text())
            assert reply["status"] == status and reply["detail"][0]["loc"] == loc, reply
        assert reply["id"] == 3 and "analyze" in reply["detail"][0]["msg"]
        ws.send_text(json.dumps({"id": 4, "path": "analyze", "body": {"freq_hz": [1.0] * 500_000}}))
        assert json.loads(ws.receive_text())["status"] == 413
        ws.send_bytes(json.dumps({"id": 6, "path": "analyze", "body": ANALYZE}).encode())  # binary frames too
        assert json.loads(ws.receive_text())["status"] == 200


class HeldSimulations(Computations):
    """Simulations that wait until the test releases them."""

    def __init__(self):
        super().__init__()
        self.release, self.started = threading.Event(), threading.Semaphore(0)

    def simulate(self, req):
        self.started.release()
        assert self.release.wait(10)
        return {"held": True}


@pytest.fixture
def held_simulations(client):
    held = HeldSimulations()
    with overridden(client, deps.computations, held):
        yield held.release, held.started
    held.release.set()


def test_answers_go_out_as_they_finish(client, held_simulations):
    release, started = held_simulations
    with client.websocket_connect("/api/live") as ws:
        ws.send_text(json.dumps({"id": 1, "path": "simulate", "body": SIMULATE}))
        assert started.acquire(timeout=10)
        # the analysis sent after the simulation is answered while the simulation still runs
        assert ask(ws, 2, "analyze", ANALYZE)["id"] == 2
        release.set()
        assert json.loads(ws.receive_text()) == {
            "id": 1,
            "status": 200,
            "server_ms": pytest.approx(0, abs=1e4),
            "body": {"held": True},
        }


def test_requests_computing_at_once_are_limited(client, held_simulations):
    release, _ = held_simulations
    with (
        overridden(client, deps.settings, deps.Settings(live_max_pending=2)),
        client.websocket_connect("/api/live") as ws,
    ):
        for msg_id in range(3):
            ws.send_text(json.dumps({"id": msg_id, "path": "simulate", "body": SIMULATE}))
        refused = json.loads(ws.receive_text())
        assert refused["id"] == 2 and refused["status"] == 429
        release.set()
        assert sorted(json.loads(ws.receive_text())["id"] for _ in range(2)) == [0, 1]


LOG_ID = r"internal error \(log id ([0-9a-f]{12})\)"


class BrokenAnalyses(Computations):
    def analyze(self, req):
        raise RuntimeError("boom")


def test_a_failure_is_answered_with_500(client):
    with overridden(client, deps.computations, BrokenAnalyses()), client.websocket_connect("/api/live") as ws:
        reply = ask(ws, 9, "analyze", ANALYZE)
        # a log id, never the exception's text
        assert reply["status"] == 500 and re.fullmatch(LOG_ID, reply["detail"][0]["msg"])
        assert "boom" not in json.dumps(reply)
        assert ask(ws, 10, "simulate", SIMULATE)["status"] == 200


def test_an_http_failure_is_a_500_with_a_log_id(client, caplog):
    fresh = TestClient(client.app, raise_server_exceptions=False)
    with overridden(client, deps.computations, BrokenAnalyses()):
        r = fresh.post("/api/analyze", json=ANALYZE | {"harmonics": 7})  # not an answer the cache holds
    assert r.status_code == 500 and "boom" not in r.text
    (issue,) = r.json()["detail"]
    match = re.fullmatch(LOG_ID, issue["msg"])
    assert match is not None
    log_id = match.group(1)
    assert any(log_id in rec.getMessage() and rec.exc_info for rec in caplog.records)  # the log has the exception


def test_a_client_leaving_mid_request_harms_nobody(client, held_simulations):
    release, started = held_simulations
    with client.websocket_connect("/api/live") as ws:
        ws.send_text(json.dumps({"id": 1, "path": "simulate", "body": SIMULATE}))
        assert started.acquire(timeout=10)
    release.set()  # its answer has nowhere to go
    with client.websocket_connect("/api/live") as ws:
        assert ask(ws, 2, "analyze", ANALYZE)["status"] == 200
