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
