"""/api/sweep: a job started, polled until done, its values those of resetlab.sweep; refusals naming the field or
the limit; a cancel stops the job with the cells computed so far."""

import time

import numpy as np
import pytest

import resetlab

GRID = {"w_r_rad_s": {"min": 500.0, "max": 2000.0, "points": 3, "scale": "log"}, "gamma": [0.0, 0.5]}


def _wait(client, job_id, limit_s=60.0):
    deadline = time.monotonic() + limit_s
    while time.monotonic() < deadline:
        s = client.get(f"/api/sweep/{job_id}").json()
        if s["status"] != "running":
            return s
        time.sleep(0.05)
    raise AssertionError("the sweep did not finish")


def test_a_sweep_job_answers_the_values_of_resetlab_sweep(client):
    body = {"controller": {"preset": "cglp_pi2d"}, "grid": GRID, "metrics": ["pm_deg", "gm_db", "lead_deg_at_wc"]}
    r = client.post("/api/sweep", json=body)
    assert r.status_code == 202
    started = r.json()
    assert started["poll"] == f"/api/sweep/{started['job_id']}" and started["cells"] == 6
    assert 0 < started["estimated_work_s"] < 1
    s = _wait(client, started["job_id"])
    assert s["status"] == "done" and s["progress"] == 1.0 and s["cells_done"] == 6
    assert s["where"].startswith("local pool") and s["error"] is None
    assert [a["name"] for a in s["axes"]] == ["w_r_rad_s", "gamma"]
    w_r = np.logspace(np.log10(500), np.log10(2000), 3)
    np.testing.assert_allclose(s["axes"][0]["values"], w_r, rtol=1e-15)
    ref = resetlab.sweep("cglp_pi2d", {"w_r_rad_s": list(w_r), "gamma": [0.0, 0.5]}, ["pm_deg", "gm_db"], workers=2)
    assert np.asarray(s["result"]["pm_deg"]).shape == (3, 2)
    np.testing.assert_array_equal(s["result"]["pm_deg"], ref["pm_deg"])
    np.testing.assert_array_equal(s["result"]["gm_db"], ref["gm_db"])


def test_one_axis_answers_a_flat_list_and_nulls_for_undefined_cells(client):
    body = {
        "controller": {"preset": "cglp_pi2d", "params": {"w_r_rad_s": 1500.0}},
        "grid": {"gamma": [0.0, 0.5]},
        "metrics": ["rms", "stable"],
        "scenario": {"kind": "sine", "target": "disturbance", "freq_hz": 10.0, "duration_s": 1.0},
    }
    s = _wait(client, client.post("/api/sweep", json=body).json()["job_id"])
    assert s["status"] == "done" and len(s["result"]["rms"]) == 2
    assert all(isinstance(v, float) and 0.001 < v < 0.1 for v in s["result"]["rms"])
    assert s["result"]["stable"] == [1.0, 1.0]


@pytest.mark.parametrize(
    ("body", "loc", "words"),
    [
        ({"grid": {"w_x": [1.0]}}, ["body", "grid", "w_x"], "not a numeric parameter"),
        ({"grid": {"gamma": [2.0]}}, ["body", "grid", "gamma"], "outside"),
        (
            {"grid": {"gamma": {"min": -1, "max": 1, "points": 3, "scale": "log"}}},
            ["body", "grid", "gamma", "min"],
            "positive",
        ),
        ({"grid": {"gamma": [0.0]}, "metrics": ["rms"]}, ["body", "scenario"], "need a scenario"),
        (
            {"grid": {"gamma": [0.0]}, "controller": {"ss": {"A": [[-1.0]], "B": [[1.0]], "C": [[1.0]], "D": [[0.0]]}}},
            ["body", "controller"],
            "give a preset",
        ),
        (
            {"grid": {"gamma": [0.0]}, "controller": {"preset": "pid", "params": {"k_q": 1.0}}},
            ["body", "controller", "params", "k_q"],
            "unknown parameter",
        ),
    ],
)
def test_refusals_name_the_field(client, body, loc, words):
    r = client.post("/api/sweep", json={"controller": {"preset": "cglp_pi2d"}} | body)
    assert r.status_code == 422
    d = r.json()["detail"][0]
    assert d["loc"] == loc and words in d["msg"]


def test_three_axes_and_long_axes_are_refused_by_the_schema(client):
    three = {"gamma": [0.0], "k_p": [1.0], "w_i_rad_s": [1.0]}
    assert client.post("/api/sweep", json={"controller": {"preset": "pid"}, "grid": three}).status_code == 422
    long = {"gamma": {"min": 0, "max": 0.5, "points": 101}}
    r = client.post("/api/sweep", json={"controller": {"preset": "pid"}, "grid": long})
    assert r.status_code == 422 and r.json()["detail"][0]["loc"][:3] == ["body", "grid", "gamma"]


def test_an_oversize_grid_is_refused_naming_the_limit_and_the_estimate(client):
    body = {
        "controller": {"preset": "cglp_pi2d"},
        "grid": {
            "w_r_rad_s": {"min": 300, "max": 3000, "points": 50, "scale": "log"},
            "gamma": {"min": 0, "max": 0.5, "points": 50},
        },
        "metrics": ["rms"],
        "scenario": {"kind": "noise", "target": "disturbance", "duration_s": 60.0},
    }
    r = client.post("/api/sweep", json=body)
    assert r.status_code == 422
    msg = r.json()["detail"][0]["msg"]
    assert "s a sweep may take on 2 worker slots (120 s each)" in msg and "2,500 cells × 1 metric" in msg
    est = float(msg.split("estimated ")[1].split(" s")[0])
    assert est > 240  # 2,500 runs of 600,000 samples


def test_cancel_stops_the_sweep_and_keeps_the_cells_computed(client):
    body = {
        "controller": {"preset": "cglp_pi2d"},
        "grid": {
            "w_r_rad_s": {"min": 300, "max": 3000, "points": 60, "scale": "log"},
            "gamma": {"min": -0.5, "max": 0.5, "points": 60},
        },
        "metrics": ["pm_deg"],
    }
    job = client.post("/api/sweep", json=body).json()["job_id"]
    while client.get(f"/api/sweep/{job}").json()["cells_done"] == 0:
        time.sleep(0.02)
    t0 = time.monotonic()
    s = client.delete(f"/api/sweep/{job}").json()
    assert time.monotonic() - t0 < 3.0
    assert s["status"] == "cancelled" and 0 < s["cells_done"] < 3600
    values = np.array(s["result"]["pm_deg"], dtype=float)
    assert np.isfinite(values).sum() == s["cells_done"]
    time.sleep(0.5)  # nothing runs on: the job's state stays as it was
    assert client.get(f"/api/sweep/{job}").json()["cells_done"] == s["cells_done"]
    assert client.get("/api/sweep/doesnotexist").status_code == 404
    assert client.delete("/api/sweep/doesnotexist").status_code == 404


def test_a_server_started_with_a_dask_scheduler_sweeps_there(new_client):
    distributed = pytest.importorskip("distributed")
    cluster = distributed.LocalCluster(n_workers=1, threads_per_worker=2, processes=False, dashboard_address=None)
    with cluster:
        client = new_client(static_dir=None, dask_scheduler=cluster.scheduler_address)
        body = {"controller": {"preset": "cglp_pi2d"}, "grid": {"gamma": [0.0, 0.5]}, "metrics": ["pm_deg"]}
        s = _wait(client, client.post("/api/sweep", json=body).json()["job_id"])
        assert s["status"] == "done" and s["where"] == f"dask {cluster.scheduler_address}"
        ref = resetlab.sweep("cglp_pi2d", {"gamma": [0.0, 0.5]}, ["pm_deg"], workers=2)
        np.testing.assert_array_equal(s["result"]["pm_deg"], ref["pm_deg"])
        client.app.state.sweeps.executor().client.close()


def test_a_sweep_of_a_triggered_controller_triggers_every_cell(client, assert_refused):
    lag = {"num": [1.0], "den": [1 / (2 * np.pi * 0.28), 1.0]}
    body = {"controller": {"preset": "picid", "reset_trigger": lag}, "grid": {"w_i2_rad_s": [150.0, 250.0]}}
    s = _wait(client, client.post("/api/sweep", json=body).json()["job_id"])
    lag_tf = resetlab.tf(lag["num"], lag["den"])
    ref = resetlab.sweep(resetlab.preset("picid", reset_trigger=lag_tf), {"w_i2_rad_s": [150.0, 250.0]}, ["pm_deg"])
    np.testing.assert_array_equal(s["result"]["pm_deg"], ref["pm_deg"])
    bad = body | {"controller": {"preset": "picid", "reset_trigger": {"num": [1.0], "den": [1.0, -1.0]}}}
    assert_refused(client.post("/api/sweep", json=bad), ["body", "controller", "reset_trigger"], "stable")
