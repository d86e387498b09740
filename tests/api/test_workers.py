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

from processes import all_exit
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
    here = dumps(compute.Computations().analyze(req).content())
    compute._ANALYSES.clear()
    there = dumps(compute.Computations(pool).analyze(req).content())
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
        out = orjson.loads(dumps(compute.Computations(w).analyze(AnalyzeRequest.model_validate(_body(92.5))).content()))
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


def _children(pid: int) -> list[int]:
    out = []
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if int(fields[1]) == pid:
            out.append(int(stat.parent.name))
    return out


@pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="reads /proc")
def test_the_workers_of_a_killed_server_exit(tmp_path):
    import socket
    import subprocess
    import sys
    import urllib.request

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    serve = ["serve", "--port", str(port), "--no-viser", "--analysis-workers", "1"]
    server = subprocess.Popen([sys.executable, "-m", "resetlab", *serve], stdout=subprocess.DEVNULL)
    try:
        for _ in range(600):
            try:
                with urllib.request.urlopen(f"http://127.0.0.1:{port}/api/health", timeout=5) as r:
                    if orjson.loads(r.read())["analysis_workers"] == 1:
                        break
            except OSError:
                pass
            time.sleep(0.1)
        else:
            pytest.fail("the worker did not start")
        spawned = [p for p in _children(server.pid) if "spawn_main" in Path(f"/proc/{p}/cmdline").read_text()]
        assert len(spawned) == 1
        server.kill()
        server.wait(10)
        assert all_exit(spawned, within_s=5)
    finally:
        server.kill()


@pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="reads /proc")
def test_workers_spawned_just_before_their_server_dies_exit_too():
    import subprocess
    import sys

    script = (
        "import os\n"
        "from resetlab.api import workers\n"
        "w = workers.AnalysisWorkers(2)\n"
        "w.executors = [w._spawn() for _ in range(2)]\n"
        "for ex in w.executors: ex.submit(workers._ready)\n"
        "print(' '.join(str(p) for ex in w.executors for p in ex._processes), flush=True)\n"
        "os._exit(9)  # killed while its workers still load the numerics\n"
    )
    out = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=60)
    pids = [int(p) for p in out.stdout.split()]
    assert len(pids) == 2, out.stderr
    assert all_exit(pids, within_s=30)
