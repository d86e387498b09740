"""/api/closed_loop_check and /api/stability."""

import numpy as np


def test_closed_loop_check_route(client):
    r = client.post("/api/closed_loop_check", json={"controllers": [{"preset": "picid"}], "freq_hz": [5.0, 150.0]})
    assert r.status_code == 200
    p5, p150 = r.json()["results"][0]["points"]
    assert abs(p150["deviation_db"]) < 1 and p150["resets_as_assumed"] is True
    assert p5["resets_as_assumed"] is False and p5["resets_per_period"] > 2.5
    frd = {"kind": "frd", "freq_hz": [1, 2], "re": [1, 1], "im": [0, 0]}
    r = client.post("/api/closed_loop_check", json={"plant": frd, "controllers": [{"preset": "pid"}], "freq_hz": [10]})
    assert r.status_code == 422 and r.json()["detail"][0]["loc"] == ["body", "plant"]


def test_stability_route(client):
    r = client.post("/api/stability", json={"controllers": [{"preset": "pid"}, {"preset": "c_hpf"}], "pade_order": 2})
    assert r.status_code == 200
    a, b = r.json()["results"]
    assert a["verdict"] == "certified" and b["verdict"] == "not certified" and "H_beta" in a["test"]
    assert any("order 2" in s for s in a["assumptions"])


def test_closed_loop_check_steady_state_fields_and_limits(client):
    f = [float(x) for x in np.geomspace(1, 1000, 40)]
    r = client.post("/api/closed_loop_check", json={"controllers": [{"preset": "pid"}], "freq_hz": f})
    assert r.status_code == 200
    pts = r.json()["results"][0]["points"]
    assert [p["freq_hz"] for p in pts] == f
    assert all(p["converged"] and p["residual"] <= 1e-6 and p["orbit_samples"] > 0 for p in pts)
    assert all(abs(p["sim_freq_hz"] - p["freq_hz"]) <= 3e-5 * p["freq_hz"] and p["settled_s"] > 0 for p in pts)
    for bad in ([10.0] * 201, [0.05], [2500.0]):
        r = client.post("/api/closed_loop_check", json={"controllers": [{"preset": "pid"}], "freq_hz": bad})
        assert r.status_code == 422 and r.json()["detail"][0]["loc"][:2] == ["body", "freq_hz"], bad
    # the run-length cap bounds the request: 8 controllers × 200 frequencies could run too long
    r = client.post("/api/closed_loop_check", json={"controllers": [{"preset": "pid"}] * 8, "freq_hz": [1.0] * 200})
    assert r.status_code == 422 and "freq_hz" in r.json()["detail"][0]["loc"]
