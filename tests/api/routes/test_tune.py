"""/api/tune: a job started, polled until done; unknown jobs and refused requests."""

import threading
import time

import pytest


def test_tune_job_route(client):
    r = client.post("/api/tune", json={"maxiter": 1, "popsize": 3, "duration_s": 2.0, "pm_floor_deg": 22})
    assert r.status_code == 202
    job = r.json()["job_id"]
    for _ in range(600):
        s = client.get(f"/api/tune/{job}").json()
        if s["status"] != "running":
            break
        time.sleep(0.1)
    assert s["status"] == "done" and s["progress"] == 1.0 and s["best"]["phase_margin_deg"] >= 22
    assert len(s["trajectory"]) >= 6 and s["params"]["w_r_rad_s"] == s["best"]["w_r_rad_s"]
    assert client.get("/api/tune/doesnotexist").status_code == 404
    assert client.post("/api/tune", json={"pm_floor_deg": 95}).status_code == 422


def test_the_status_says_why_the_best_is_what_it_is(client):
    """The paper's design misses the 25° floor by 4.39°: the finished job says so in words, with the margin."""
    r = client.post("/api/tune", json={"maxiter": 1, "popsize": 3, "duration_s": 2.0})
    s = _wait(client, r.json()["job_id"])
    assert s["status"] == "done" and s["baseline"]["feasible"] is False
    assert abs(s["baseline_pm_shortfall_deg"] - 4.39) < 0.01
    assert s["outcome"] == "feasible_found" and s["stop_reason"] == "iteration_limit"
    assert s["reasons"][0].startswith("The baseline (the current design) is infeasible: its PM is 20.6°")
    assert "Maximum number of iterations" not in s["message"]


def test_cancel_stops_the_job_on_the_server_and_keeps_the_best_so_far(client):
    r = client.post("/api/tune", json={"maxiter": 20, "popsize": 15, "duration_s": 2.0, "pm_floor_deg": 15})
    job = r.json()["job_id"]
    for _ in range(200):  # until a few designs are in
        if len(client.get(f"/api/tune/{job}").json()["trajectory"]) >= 3:
            break
        time.sleep(0.02)
    started = time.monotonic()
    s = client.delete(f"/api/tune/{job}").json()
    assert time.monotonic() - started < 1.0
    assert s["status"] == "cancelled" and s["stop_reason"] == "cancelled" and s["progress"] == 1.0
    assert 3 <= len(s["trajectory"]) < 20 * 15 * 2 and s["best"] is not None and s["params"] is not None
    assert s["reasons"][-1].endswith("the best so far is kept.")
    # the worker is gone: nothing more is tried, and two new jobs can start (MAX_RUNNING = 2)
    tried = len(s["trajectory"])
    time.sleep(0.3)
    assert len(client.get(f"/api/tune/{job}").json()["trajectory"]) == tried
    assert not any(t.name == f"tune-{job}" for t in threading.enumerate())
    others = [client.post("/api/tune", json={"maxiter": 1, "popsize": 3, "duration_s": 1.0}) for _ in range(2)]
    assert [o.status_code for o in others] == [202, 202]
    for o in others:
        client.delete(f"/api/tune/{o.json()['job_id']}")
    # a finished job is left as it is; an unknown one is a 404
    assert client.delete(f"/api/tune/{job}").json()["trajectory"] == s["trajectory"]
    assert client.delete("/api/tune/doesnotexist").status_code == 404


@pytest.mark.parametrize("floor", [-5, 0, 90])
def test_a_pm_floor_outside_0_to_90_degrees_is_refused_naming_the_field(client, floor):
    r = client.post("/api/tune", json={"pm_floor_deg": floor})
    assert r.status_code == 422
    assert r.json()["detail"][0]["loc"] == ["body", "pm_floor_deg"]


def _wait(client, job: str) -> dict:
    for _ in range(600):
        s = client.get(f"/api/tune/{job}").json()
        if s["status"] != "running":
            return s
        time.sleep(0.1)
    raise AssertionError("the tuning job did not finish")
