"""Analyses in worker processes (api/workers.py): the same bytes as in the request's thread, the same refusals,
a worker that dies replaced, no answer files left behind."""

import math
import os
import signal
import threading
import time
from pathlib import Path

import orjson
import pytest

from resetlab.api import compute, workers
from resetlab.api.errors import FieldError
from resetlab.api.schemas import AnalyzeRequest
from resetlab.api.serialize import dumps
from resetlab.core import cancel
from resetlab.core.params import PRESETS


@pytest.fixture(scope="module")
def pool():
    w = workers.AnalysisWorkers(2)
    w.start()
    yield w
    w.shutdown()


def _body(w_i: float, **kw):
    return {
        "controllers": [{"preset": p, "params": {"w_i_rad_s": w_i}} for p in PRESETS],
        "grid": {"f_min_hz": 1.0, "f_max_hz": 1000.0, "points": 200},
        "harmonics": 5,
    } | kw


def _spooled() -> set[str]:
    spool = Path(workers.SPOOL_DIR or "/tmp")
    return {p.name for p in spool.glob("resetlab-*")}


def test_workers_answer_the_same_bytes_as_the_request_thread(pool):
    before = _spooled()
    req = AnalyzeRequest.model_validate(_body(91.5))
    compute._ANALYSES.clear()
    here = dumps(compute.Computations().analyze(req))
    compute._ANALYSES.clear()
    there = dumps(compute.Computations(pool).analyze(req))
    assert there == here
    out = orjson.loads(there)
    assert [r["id"] for r in out["results"]] == list(PRESETS)
    assert len(there) > workers.FILE_BYTES * len(PRESETS)  # the answers came back as files
    assert _spooled() == before  # and the files are gone


def test_a_refusal_in_a_worker_names_the_controller_and_the_reason(pool):
    unstable = {"series": [{"tf": {"num": [1], "den": [1, -2]}}, {"tf": {"num": [1], "den": [1, 0]}, "reset": 0}]}
    req = AnalyzeRequest.model_validate(
        {"controllers": [{"preset": "pid"}, {"blocks": unstable}], "freq_hz": [1.0, 10.0], "margins": False}
    )
    with pytest.raises(FieldError) as here:
        compute.Computations().analyze(req)
    with pytest.raises(FieldError) as there:
        compute.Computations(pool).analyze(req)
    assert there.value.loc == here.value.loc == ("body", "controllers", 1)
    assert there.value.msg == here.value.msg
    assert "positive real part" in there.value.msg


def test_the_heaviest_controllers_are_spread_over_the_workers(pool):
    tasks, weights = [(k,) for k in range(6)], [49, 49, 49, 49, 9, 9]
    out = pool.map(_pid_of_worker, tasks, weights)
    pids = [value.decode() for _, value in out]
    assert len(set(pids)) == 2
    assert {pids[0], pids[1]} == set(pids)  # the first two (heaviest) went to different workers
    assert sorted(pids[:4]).count(pids[0]) == 2  # four heavy ones: two each


def _pid_of_worker(k: int) -> bytes:
    time.sleep(0.05)
    return str(os.getpid()).encode()


def test_a_worker_that_dies_is_replaced_and_its_analyses_computed_anyway():
    w = workers.AnalysisWorkers(1)
    w.start()
    try:
        (pid,) = [p for ex in w.executors if ex is not None for p in ex._processes]
        os.kill(pid, signal.SIGKILL)
        time.sleep(0.2)
        compute._ANALYSES.clear()
        out = orjson.loads(dumps(compute.Computations(w).analyze(AnalyzeRequest.model_validate(_body(92.5)))))
        assert len(out["results"]) == len(PRESETS)
        assert all(math.isfinite(r["margins"]["phase_margin_deg"]) for r in out["results"])
        compute._ANALYSES.clear()
        again = w.map(_pid_of_worker, [(0,)], [1.0])  # the replacement answers
        assert int(again[0][1]) != pid
    finally:
        w.shutdown()


def test_a_cancelled_request_stops_waiting_and_leaves_no_files(pool):
    before = _spooled()
    compute._ANALYSES.clear()
    req = AnalyzeRequest.model_validate(_body(93.5, closed_loop=True))
    gone = threading.Event()
    threading.Timer(0.01, gone.set).start()
    t = time.perf_counter()
    with pytest.raises(cancel.Cancelled), cancel.scope(gone):
        compute.Computations(pool).analyze(req)
    assert time.perf_counter() - t < 5.0
    time.sleep(1.0)  # batches that had started finish; their files are collected when they do
    pool.map(_pid_of_worker, [(0,), (1,)], [1.0, 1.0])
    assert _spooled() == before


def test_health_counts_the_workers_once_they_run():
    from fastapi.testclient import TestClient

    from resetlab.api import create_app

    app = create_app(static_dir=None, analysis_workers=1)
    with TestClient(app) as client:
        assert client.get("/api/health").json()["analysis_workers"] == 0  # not started: analyses run in threads
        app.state.computations.workers.start()
        try:
            assert client.get("/api/health").json()["analysis_workers"] == 1
            r = client.post("/api/analyze", json={"controllers": [{"preset": "picid"}], "freq_hz": [5.0, 50.0]})
            assert r.status_code == 200 and r.json()["results"][0]["margins"]["phase_margin_deg"] > 0
        finally:
            app.state.computations.workers.shutdown()
