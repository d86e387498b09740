"""The computations behind the routes: the compiled-controller cache and the analyses-first gate."""

import time

import numpy as np

from resetlab.api.compute import controller
from resetlab.api.schemas import ControllerSpec
from resetlab.core.presets import preset


def test_compiled_controllers_are_shared_only_by_equal_specs(new_client):
    def spec(**p):
        return ControllerSpec.model_validate({"preset": "cglp_pi2d", "params": p})

    a, b = controller(spec(w_r_rad_s=1000.0), 0), controller(spec(w_r_rad_s=1000.0), 3)
    c = controller(spec(w_r_rad_s=1000.0001), 0)
    assert a is b and c is not a
    assert not np.array_equal(a.system.A, c.system.A)
    np.testing.assert_array_equal(a.system.A, preset("cglp_pi2d", w_r_rad_s=1000.0).system.A)
    # a simulation right after an analysis of the same design gets the analysis' compiled controller
    client = new_client()
    ctl = [{"preset": "picid", "params": {"w_c_rad_s": 901.25}}]
    client.post("/api/analyze", json={"controllers": ctl, "freq_hz": [10.0], "margins": False})
    analysed = controller(ControllerSpec.model_validate(ctl[0]), 0)
    sim = client.post("/api/simulate", json={"controllers": ctl, "scenario": {"kind": "step", "duration_s": 0.02}})
    assert sim.status_code == 200 and sim.json()["results"][0]["stable"]
    assert controller(ControllerSpec.model_validate(ctl[0]), 0) is analysed


def test_simulations_yield_to_a_running_analysis(client):
    body = {"controllers": [{"preset": "pid"}], "scenario": {"kind": "step", "duration_s": 0.02}}
    assert client.post("/api/simulate", json=body).status_code == 200
    gate = client.app.state.computations.analyses_first
    with gate:  # an analysis is running: the simulation waits for it, at most max_wait_s
        started = time.perf_counter()
        r = client.post("/api/simulate", json=body)
        held_s = time.perf_counter() - started
    assert r.status_code == 200 and gate.max_wait_s * 0.9 <= held_s < gate.max_wait_s + 5
    started = time.perf_counter()
    client.post("/api/simulate", json=body)
    assert time.perf_counter() - started < held_s  # no wait once it is done


def _overlap(monkeypatch, body: dict, work_s: float | None = None) -> int:
    """The most analyses of ``body`` (sent from 3 threads at once) whose controllers were computed at the same time."""
    import threading

    from resetlab.api import compute
    from resetlab.api.schemas import AnalyzeRequest
    from resetlab.core import cost

    lock, running, most = threading.Lock(), [0], [0]

    def slow(c, *args, **kw):
        with lock:
            running[0] += 1
            most[0] = max(most[0], running[0])
        time.sleep(0.1)
        with lock:
            running[0] -= 1
        return b"{}"

    monkeypatch.setattr(compute, "analysis_result", slow)
    compute._ANALYSES.clear()  # each call computes its controllers
    if work_s is not None:
        monkeypatch.setattr(compute, "analyze_cost", lambda req: cost.Cost(work_s, 0.0, 0.0, "", ""))
    comp = compute.Computations()
    req = AnalyzeRequest.model_validate(body)
    threads = [threading.Thread(target=comp.analyze, args=(req,)) for _ in range(3)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    return most[0]


def test_analyses_with_margins_run_one_at_a_time_and_the_others_beside(monkeypatch):
    body = {"controllers": [{"preset": "pid"}], "freq_hz": [10.0, 100.0]}
    assert _overlap(monkeypatch, body) == 1  # margins (the default): one at a time
    drag = body | {"margins": False, "closed_loop": False}
    assert _overlap(monkeypatch, drag) == 3  # a drag step: beside each other
    assert _overlap(monkeypatch, body, work_s=5.0) == 3  # estimated above SERIAL_WORK_S: beside the small ones
